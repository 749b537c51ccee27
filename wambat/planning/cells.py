"""Step 2 of Section 6 for many (pose, ω2) cells by table lookup: the NumPy reference.

The cells' feasibility test of the tabulated path (`StateSpace.extend(..., table=...,
solve=False)`): for a cell (pose p, ω2)
- (58), (61)-(64) for joint 2: ω2 in joint 2's reachable set at φ2 (reason 1 if not);
- step 2(a): [ζ_a, ζ_b] = hull of joint 1's reachable ω1 ∩ the half-line of (55), u_on −
  (k1 ω1 + k2 ω2) < −margin with k = n̂ᵀ J of eq. (54) (reason 2 if empty);
- step 2(b)i-ii: ω1 at l + 1 points of [ζ_a, ζ_b]; each impact by the per-pose impulse table
  (I = ‖v⁻‖ Î(θ), `wambat.planning.impulse_table`; v⁻ = u_o − J ω, eqs. (2), (52)); the
  object's v⁺, ω⁺ by eqs. (6), (7); the sign of (53) by the task table's
  g = ‖v⁺‖ − v*(α, ω⁺) (`wambat.planning.task_table`); points outside joint 1's reachable set
  dropped;
- feasible where two consecutive points bracket a sign change (reason 3 if none); ω1 is the
  bracket's linear-interpolation root (the midpoint where that is not finite).

`cells_numba.feasible_cells` is the compiled twin (same arguments, same numbers); the tests
compare both. Inputs are packed per pose by `pack_poses` (columns `COLUMNS`).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["COLUMNS", "feasible_cells", "pack_poses", "sample_ranges"]

# per-pose columns of the packed (m, 17) array
COLUMNS = ("zeta_lo", "zeta_hi", "k1", "k2", "u_on", "uo_x", "uo_y", "J00", "J01", "J10",
           "J11", "n_x", "n_y", "t_x", "t_y", "r_x", "r_y")
APPROACH_MARGIN = 1e-6   # [m/s] v_n⁻ must be below −this for the impact condition (55)


def pack_poses(zeta_lo, zeta_hi, k1, k2, u_on, u_o, J, n, t, r_o) -> np.ndarray:
    """The per-pose quantities (m,) / (m, 2) / (m, 2, 2) as one contiguous (m, 17) array."""
    cols = [zeta_lo, zeta_hi, k1, k2, u_on, u_o[:, 0], u_o[:, 1], J[:, 0, 0], J[:, 0, 1],
            J[:, 1, 0], J[:, 1, 1], n[:, 0], n[:, 1], t[:, 0], t[:, 1], r_o[:, 0], r_o[:, 1]]
    return np.ascontiguousarray(np.stack([np.asarray(c, float) for c in cols], axis=-1))


def impact_bracket(lo, hi, k1, k2, u_on, omega2) -> tuple[np.ndarray, np.ndarray]:
    """[lo, hi] (K,) of ω1 cut by the impact condition (55): the approach velocity
    u_on − (k1 ω1 + k2 ω2) < −margin ⇔ k1 ω1 > u_on − k2 ω2 + margin; NaN where no ω1 meets it."""
    with np.errstate(divide="ignore", invalid="ignore"):
        bound = (u_on - k2 * omega2 + APPROACH_MARGIN) / k1                 # eq. (55)
    lo = np.where(k1 > 0.0, np.fmax(lo, bound), lo)
    hi = np.where(k1 < 0.0, np.fmin(hi, bound), hi)
    never = (k1 == 0.0) & ~(k2 * omega2 > u_on + APPROACH_MARGIN)
    return np.where(never, np.nan, lo), np.where(never, np.nan, hi)


def _omega1_range(P, pose, omega2):
    return impact_bracket(P[pose, 0], P[pose, 1], P[pose, 2], P[pose, 3], P[pose, 4], omega2)


def _contains(lo, hi, x):
    """x (K, q) in the unions lo, hi (K, r)."""
    return np.any((lo[:, None, :] <= x[..., None]) & (x[..., None] <= hi[:, None, :]), axis=-1)


def _after(P, unit, obj, pose, w1, w2):
    """v⁺ (K, q, 2), ω⁺ (K, q), valid (K, q) at the points ω1 = w1 (K, q), ω2 = w2 (K,)."""
    v_o, omega_o, mass, sigma = obj
    Pk = P[pose][:, None, :]
    vx = Pk[..., 5] - (Pk[..., 7] * w1 + Pk[..., 8] * w2[:, None])        # eqs. (2), (52)
    vy = Pk[..., 6] - (Pk[..., 9] * w1 + Pk[..., 10] * w2[:, None])
    vn = Pk[..., 11] * vx + Pk[..., 12] * vy
    vt = Pk[..., 13] * vx + Pk[..., 14] * vy
    speed = np.sqrt(vn * vn + vt * vt)             # as the compiled twin
    D = unit.shape[1]
    x = np.clip((np.arctan2(vn, vt) + math.pi) * (D - 1) / math.pi, 0.0, D - 1.0)
    i0 = np.minimum(np.floor(x).astype(int), D - 2)
    f = x - i0
    U = unit[pose[:, None], i0]
    U1 = unit[pose[:, None], i0 + 1]
    ix = speed * ((1 - f) * U[..., 0] + f * U1[..., 0])                   # I = ‖v⁻‖ Î(θ)
    iy = speed * ((1 - f) * U[..., 1] + f * U1[..., 1])
    valid = (vn < 0.0) & np.isfinite(ix) & np.isfinite(iy)
    v = np.stack([v_o[0] + ix / mass, v_o[1] + iy / mass], axis=-1)      # eq. (6)
    w = omega_o + (Pk[..., 15] * iy - Pk[..., 16] * ix) / sigma          # eq. (7)
    return v, w, valid


def sample_ranges(P, reach2_lo, reach2_hi, unit, obj, pose, omega2, n):
    """(spin min, spin max, launch angle max, count) of the valid impacts at the l + 1 points
    of every cell with a reachable ω2 and a non-empty [ζ_a, ζ_b]: the task table's range."""
    v, w, valid, _, _, _ = _points(P, reach2_lo, reach2_hi, unit, obj, pose, omega2, n)
    if not valid.any():
        return 0.0, 0.0, 0.0, 0
    alpha = np.arctan2(v[..., 1], v[..., 0])[valid]
    return float(w[valid].min()), float(w[valid].max()), float(alpha.max()), int(valid.sum())


def _points(P, reach2_lo, reach2_hi, unit, obj, pose, omega2, n):
    ok2 = _contains(reach2_lo[pose], reach2_hi[pose], omega2[:, None])[:, 0]
    lo, hi = _omega1_range(P, pose, omega2)
    ok1 = ok2 & (lo <= hi)
    frac = np.linspace(0.0, 1.0, n + 1)
    w1 = np.where(ok1[:, None], lo[:, None] + (hi - lo)[:, None] * frac, 0.0)   # (K, n+1)
    v, w, valid = _after(P, unit, obj, pose, w1, omega2)
    return v, w, valid & ok1[:, None], w1, ok2, ok1


def feasible_cells(P, reach1_lo, reach1_hi, reach2_lo, reach2_hi, unit, obj, table, pose,
                   omega2, n):
    """(found (K,), ω1 (K,) [rad/s], reason (K,)) for cells pose (K,), ω2 (K,) [rad/s].

    P (m, 17) from `pack_poses`; reach*_lo, _hi (m, r) the joints' reachable unions; unit
    (m, D, 2) the impulse table's Î; obj = (v_o (2,), ω_o, m_o, σ_o) at t*; table =
    (alpha (A,), spin (S,), speed (A, S), sight) of the task table; n = l subintervals."""
    alpha_t, spin_t, star_t, sight = table
    v, w, valid, w1, ok2, ok1 = _points(P, reach2_lo, reach2_hi, unit, obj, pose, omega2, n)
    alpha = np.arctan2(v[..., 1], v[..., 0])
    speed = np.sqrt(v[..., 0] * v[..., 0] + v[..., 1] * v[..., 1])
    A, S = alpha_t.size, spin_t.size
    a = np.interp(alpha, alpha_t, np.arange(A))
    s = np.interp(w, spin_t, np.arange(S)) if S > 1 else np.zeros_like(w)
    i0 = np.clip(np.floor(a).astype(int), 0, A - 2)
    j0 = np.clip(np.floor(s).astype(int), 0, max(S - 2, 0))
    fa, fs = a - i0, s - j0
    j1 = np.minimum(j0 + 1, S - 1)
    with np.errstate(invalid="ignore"):
        star = ((1 - fa) * (1 - fs) * star_t[i0, j0] + fa * (1 - fs) * star_t[i0 + 1, j0]
                + (1 - fa) * fs * star_t[i0, j1] + fa * fs * star_t[i0 + 1, j1])
        g = speed - star                                             # ‖v⁺‖ − v*(α, ω⁺)
    g = np.where(alpha <= sight, -np.inf, g)
    g = np.where(v[..., 0] <= 0.0, np.nan, g)
    inside = (w >= spin_t[0] - 1e-9) & (w <= spin_t[-1] + 1e-9) & (alpha <= alpha_t[-1])
    g = np.where(valid & inside, g, np.nan)
    g = np.where(_contains(reach1_lo[pose], reach1_hi[pose], w1), g, np.nan)
    flip = ~np.isnan(g[:, :-1]) & ~np.isnan(g[:, 1:]) & (
        (np.sign(g[:, :-1]) != np.sign(g[:, 1:])) | (g[:, :-1] == 0.0))
    flip &= ok1[:, None]
    has = flip.any(axis=1)
    first = np.argmax(flip, axis=1)
    rows = np.arange(pose.size)
    ga, gb = g[rows, first], g[rows, first + 1]
    a1, b1 = w1[rows, first], w1[rows, first + 1]
    with np.errstate(invalid="ignore", divide="ignore"):
        root = a1 + (b1 - a1) * ga / (ga - gb)
    root = np.where(np.isfinite(root), root, 0.5 * (a1 + b1))
    omega1 = np.where(has, root, np.nan)
    reason = np.where(~ok2, 1, np.where(~ok1, 2, np.where(~np.isfinite(omega1), 3, 0)))
    return np.isfinite(omega1), omega1, reason
