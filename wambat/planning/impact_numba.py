"""The planner's exact impacts compiled (numba, cache=True): Stronge's impulse of Section 2.

`impulses(W, n, v, mu, e)` is the twin of `wambat.model.impact.solve_batch(W, n, v, mu, e)`
for what the planner reads of it — the total impulse I_r (K, 2) [N s] on the object (NaN
where the row is not a valid impact) and `valid` (K,) — under Stronge's energetic hypothesis,
the same formulas in the same order (contact frame t̂ = (n_y, −n_x); initial slip δ, eq. (12);
v_t = 0 at I_ns, eq. (14); stick or slip after it, eq. (16); the end of compression (26) or
(28); restitution by (24), (29) or (30); the impulse (17)) and the same validity rules (W
symmetric positive definite, n̂ a unit vector, v_n⁻ < 0, finite results).
`unit_impulses` fills the per-pose table of `wambat.planning.impulse_table` in one call.
The NumPy reference is `solve_batch` (the tests compare both: 1e-15 relative).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from wambat.model.impact.closed_form import SYMMETRY_TOL, UNIT_TOL

__all__ = ["impulses", "unit_impulses"]


@njit(cache=True, error_model="numpy")
def _sign(x):
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


@njit(cache=True, error_model="numpy")
def impulse(W11, W12, W21, W22, nx, ny, vx, vy, mu, e):
    """(I_x, I_y, valid) of one impact; NaN impulse when not valid (see module)."""
    tx, ty = ny, -nx                                               # t̂ × n̂ = 1
    Wnx, Wny = W11 * nx + W12 * ny, W21 * nx + W22 * ny
    Wtx, Wty = W11 * tx + W12 * ty, W21 * tx + W22 * ty
    a = nx * Wnx + ny * Wny                                        # n̂ᵀ W n̂
    b = 0.5 * (tx * Wnx + ty * Wny + nx * Wtx + ny * Wty)          # t̂ᵀ W n̂ (symmetrized)
    c = tx * Wtx + ty * Wty                                        # t̂ᵀ W t̂
    vn = nx * vx + ny * vy
    vt = tx * vx + ty * vy
    s = _sign(vt)
    smu = s * mu
    p1 = a - smu * b                                               # n̂ᵀ W δ, eq. (12)
    q1 = b - smu * c                                               # t̂ᵀ W δ
    I_ns = -vt / q1 if vt * q1 < 0.0 else math.inf                 # eq. (14)
    if vt == 0.0:
        I_ns = 0.0 * vt
    stick = abs(b) <= mu * c                                       # eq. (16)
    sig_t = -b / c if stick else -mu * _sign(b)
    p2 = a + b * sig_t                                             # n̂ᵀ W σ
    q2 = 0.0 if stick else b + c * sig_t                           # t̂ᵀ W σ
    Inc_c = -vn / p1 if p1 > 0.0 else math.inf                     # eq. (26)
    scr = I_ns <= Inc_c
    Ins_f = I_ns if scr else 0.0 * vt
    v_ns = vn + p1 * Ins_f
    Inc = Ins_f - v_ns / p2 if scr else Inc_c                      # eq. (28) or (26)
    if scr:                                                        # eqs. (19), (20)
        E_c = -0.5 * Ins_f * (vn + v_ns) + 0.5 * v_ns * v_ns / p2
    else:
        E_c = -0.5 * vn * Inc
    csr = (not scr) and I_ns <= (1.0 + e) * Inc                   # eq. (27)
    if scr:                                                        # eq. (29)
        r = 2.0 * E_c / p2
        I_nr = Inc + e * (math.sqrt(r) if r >= 0.0 else math.nan)
    elif csr:                                                      # eq. (30)
        d = I_ns - Inc
        E_s = 0.5 * p1 * (e * Inc - d) * (e * Inc + d)
        w = p1 * d
        q = w * w + 2.0 * p2 * E_s
        den = w + (math.sqrt(q) if q >= 0.0 else math.nan)
        I_nr = I_ns + (2.0 * E_s / den if den > 0.0 else 0.0 * den)
    else:
        I_nr = (1.0 + e) * Inc                                     # eq. (24)
    L1 = I_nr if I_nr < I_ns else I_ns
    L2 = I_nr - L1
    I_t = -smu * L1 + sig_t * L2                                   # eq. (17)
    ix, iy = I_nr * nx + I_t * tx, I_nr * ny + I_t * ty
    vn2 = vn + p1 * L1 + p2 * L2
    vt2 = vt + q1 * L1 + q2 * L2
    ux, uy = vn2 * nx + vt2 * tx, vn2 * ny + vt2 * ty              # v⁺ = v⁻ + W I_r
    det = a * c - b * b
    T0 = (a * vt * vt - 2.0 * b * vt * vn + c * vn * vn) / (2.0 * det)
    scale = max(max(abs(W11), abs(W22)), max(max(abs(W12), abs(W21)), 1.0))
    ok = (abs(W12 - W21) <= SYMMETRY_TOL * scale
          and abs(math.sqrt(nx * nx + ny * ny) - 1.0) <= UNIT_TOL
          and W11 > 0.0 and W11 * W22 - W12 * W21 > 0.0 and det > 0.0 and a > 0.0
          and vn < 0.0 and mu >= 0.0 and mu < math.inf and e >= 0.0 and e <= 1.0
          and abs(I_nr) < math.inf and abs(ix) < math.inf and abs(iy) < math.inf
          and abs(ux) < math.inf and abs(uy) < math.inf and abs(T0) < math.inf)
    if not ok:
        return math.nan, math.nan, False
    return ix, iy, True


@njit(cache=True, error_model="numpy")
def _impulses(W, n, v, mu, e, out, valid):
    for k in range(n.shape[0]):
        out[k, 0], out[k, 1], valid[k] = impulse(W[k, 0, 0], W[k, 0, 1], W[k, 1, 0],
                                                 W[k, 1, 1], n[k, 0], n[k, 1], v[k, 0],
                                                 v[k, 1], mu, e)


@njit(cache=True, error_model="numpy")
def _unit_impulses(W, n, t, cos_t, sin_t, mu, e, out):
    for p in range(n.shape[0]):
        for j in range(cos_t.shape[0]):
            vx = cos_t[j] * t[p, 0] + sin_t[j] * n[p, 0]
            vy = cos_t[j] * t[p, 1] + sin_t[j] * n[p, 1]
            out[p, j, 0], out[p, j, 1], _ = impulse(W[p, 0, 0], W[p, 0, 1], W[p, 1, 0],
                                                    W[p, 1, 1], n[p, 0], n[p, 1], vx, vy,
                                                    mu, e)


def impulses(W: np.ndarray, n: np.ndarray, v: np.ndarray, mu: float, e: float
             ) -> tuple[np.ndarray, np.ndarray]:
    """(I_r (K, 2) [N s], NaN where not valid; valid (K,)) for W (K, 2, 2) [1/kg], n (K, 2)
    into the object, v (K, 2) = u_o⁻ − u_b⁻ [m/s], scalar μ and e."""
    K = n.shape[0]
    out, valid = np.empty((K, 2)), np.empty(K, np.bool_)
    _impulses(np.ascontiguousarray(W, float), np.ascontiguousarray(n, float),
              np.ascontiguousarray(v, float), float(mu), float(e), out, valid)
    return out, valid


def unit_impulses(W: np.ndarray, n: np.ndarray, t: np.ndarray, theta: np.ndarray, mu: float,
                  e: float) -> np.ndarray:
    """Î (m, D, 2) for the unit approach velocities cos θ t̂ + sin θ n̂ of each pose (NaN where
    not valid): W (m, 2, 2), n, t (m, 2), θ (D,) [rad]."""
    out = np.empty((n.shape[0], theta.shape[0], 2))
    _unit_impulses(np.ascontiguousarray(W, float), np.ascontiguousarray(n, float),
                   np.ascontiguousarray(t, float), np.cos(theta), np.sin(theta), float(mu),
                   float(e), out)
    return out
