"""The per-pose terms of a state space at one t* compiled (numba, cache=True): one loop.

`pose_terms` gives, for m feasible poses, what `StateSpace.build` used to assemble from a
dozen NumPy calls: the contact Jacobian J = ∂c/∂φ of eq. (52) (columns l1 l̂1⊥ + col2 and
col2 = l2 l̂2⊥ + a n̂ − offset t̂, n̂ = side (sin ψ, −cos ψ) of eq. (41), t̂ = −side (cos ψ,
sin ψ), ψ = φ1 + φ2 + φ_b), k = n̂ᵀ J of eq. (54), the object's contact-point velocity
u_o = v_o + ω_o r_o⊥ of eq. (2) and n̂ᵀ u_o, and the inverse inertia W = I/m_o + r_o⊥ r_o⊥ᵀ/σ_o
of eq. (57). The NumPy references are `Arm.contact_jacobian` (`wambat.model.arm.planar`) and
`inverse_inertia_object`; the tests compare both (1e-14).

`stop_cut` is `stopping.stoppable_space`'s band and cut in one call: J2's stoppable band per
pose (`stopping.joint2_band`'s closed form, the same operations in the same order) and the
cut of step 1's reachable ω2 to it (`cut_union`'s loop), bit for bit with the NumPy reference.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["cut_union", "pose_columns", "pose_terms", "stop_cut"]


@njit(cache=True, error_model="numpy")
def _terms(phi, a, side, n, r_o, l1, l2, phi_b, offset, vox, voy, omega_o, mass, sigma, J,
           k, u_o, u_on, W):
    for i in range(phi.shape[0]):
        p1, p2 = phi[i, 0], phi[i, 1]
        psi = p1 + p2 + phi_b                                       # the bat's axis
        s = float(side[i])
        nx, ny = s * math.sin(psi), -(s * math.cos(psi))            # eq. (41)
        tx, ty = -s * math.cos(psi), -s * math.sin(psi)             # t̂
        c2x = l2 * -math.sin(p1 + p2) + a[i] * nx                   # l2 l̂2⊥ + a n̂
        c2y = l2 * math.cos(p1 + p2) + a[i] * ny
        if offset != 0.0:
            c2x, c2y = c2x - offset * tx, c2y - offset * ty
        c1x = l1 * -math.sin(p1) + c2x                              # l1 l̂1⊥ + col2
        c1y = l1 * math.cos(p1) + c2y
        J[i, 0, 0], J[i, 0, 1], J[i, 1, 0], J[i, 1, 1] = c1x, c2x, c1y, c2y   # eq. (52)
        k[i, 0] = n[i, 0] * c1x + n[i, 1] * c1y                     # n̂ᵀ J, eq. (54)
        k[i, 1] = n[i, 0] * c2x + n[i, 1] * c2y
        rx, ry = r_o[i, 0], r_o[i, 1]
        ux, uy = vox + omega_o * -ry, voy + omega_o * rx            # eq. (2)
        u_o[i, 0], u_o[i, 1] = ux, uy
        u_on[i] = n[i, 0] * ux + n[i, 1] * uy
        W[i, 0, 0] = 1.0 / mass + ry * ry / sigma                   # eq. (57), r⊥ = (−r_y, r_x)
        W[i, 0, 1] = -ry * rx / sigma
        W[i, 1, 0] = rx * -ry / sigma
        W[i, 1, 1] = 1.0 / mass + rx * rx / sigma


def pose_terms(phi: np.ndarray, a: np.ndarray, side: np.ndarray, n: np.ndarray,
               r_o: np.ndarray, l1: float, l2: float, phi_b: float, offset: float,
               v_o: np.ndarray, omega_o: float, mass: float, sigma: float
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(J (m, 2, 2) [m/rad], k (m, 2) [m/rad], u_o (m, 2) [m/s], n̂ᵀu_o (m,) [m/s],
    W (m, 2, 2) [1/kg]) for poses phi (m, 2) [rad] with contact offsets a (m,) [m], sides
    (m,) ±1, normals n (m, 2) into the object and r_o (m, 2) = c − o_o [m]; the links l1, l2
    [m], the bat's angle φ_b [rad] and face offset [m]; the object's v_o (2,) [m/s], ω_o
    [rad/s], mass [kg] and moment of inertia σ_o [kg m²] at t*."""
    m = phi.shape[0]
    J, k, u_o = np.empty((m, 2, 2)), np.empty((m, 2)), np.empty((m, 2))
    u_on, W = np.empty(m), np.empty((m, 2, 2))
    c = np.ascontiguousarray
    _terms(c(phi, float), c(a, float), c(side, np.int64), c(n, float), c(r_o, float),
           float(l1), float(l2), float(phi_b), float(offset), float(v_o[0]), float(v_o[1]),
           float(omega_o), float(mass), float(sigma), J, k, u_o, u_on, W)
    return J, k, u_o, u_on, W


@njit(cache=True, inline="always")
def _np_max(a, b):
    """np.maximum's rule for two floats: NaN when either is NaN, else the larger (b on ties:
    np.maximum(0.0, -0.0) is -0.0)."""
    if math.isnan(a) or math.isnan(b):
        return math.nan
    return a if a > b else b


@njit(cache=True, inline="always")
def _np_min(a, b):
    """np.minimum's rule for two floats: NaN when either is NaN, else the smaller (b on ties)."""
    if math.isnan(a) or math.isnan(b):
        return math.nan
    return a if a < b else b


@njit(cache=True)
def _cut(r_lo, r_hi, band_lo, band_hi, lo, hi):
    kept = False
    for p in range(r_lo.shape[0]):
        j = 0
        for r in range(r_lo.shape[1]):
            a, b = _np_max(r_lo[p, r], band_lo[p]), _np_min(r_hi[p, r], band_hi[p])
            if a <= b:                          # NaN: no interval
                lo[p, j], hi[p, j] = a, b
                j += 1
        kept = kept or j > 0
        for r in range(j, r_lo.shape[1]):
            lo[p, r], hi[p, r] = math.nan, math.nan
    return kept


def cut_union(r_lo: np.ndarray, r_hi: np.ndarray, band_lo: np.ndarray, band_hi: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, bool]:
    """Each row p of the interval union (r_lo, r_hi) (m, R) cut to [band_lo[p], band_hi[p]]
    (m,): the intervals left moved to the row's front in their order, NaN behind
    (`stopping.stoppable_space`'s NumPy cut, the reference); returns (lo, hi, any left)."""
    r_lo = np.ascontiguousarray(r_lo, float)
    r_hi = np.ascontiguousarray(r_hi, float)
    lo, hi = np.empty(r_lo.shape), np.empty(r_lo.shape)
    kept = _cut(r_lo, r_hi, np.ascontiguousarray(band_lo, float),
                np.ascontiguousarray(band_hi, float), lo, hi)
    return lo, hi, bool(kept)


@njit(cache=True, inline="always")
def _np_sign(x):
    """np.sign for a float (NaN stays NaN, ±0 gives 0.0)."""
    if math.isnan(x):
        return math.nan
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


@njit(cache=True, inline="always")
def _velocity_root(w0, b, J, target):
    """`stopping._velocity_root` for one pose, its operations in its order."""
    k = target - w0
    alpha = _np_sign(k) * 2.0 * abs(k) / (b + math.sqrt(b * b + 2.0 * abs(k) / J))
    return w0 + alpha * b


@njit(cache=True)
def _stop_cut(phi2, theta, w_a, a_a, tau, J, v_lo, v_hi, a_lo, a_hi, slack, r_lo, r_hi,
              lo, hi, band):
    """`stop_cut`'s compiled pass: per pose p, J2's band of ω2 it can stop from (α* of eq.
    (59) affine in ω2, `stopping.joint2_band`'s closed form) into band[p] and the reachable
    union (r_lo, r_hi)[p] cut to it into (lo, hi)[p] (`_cut`: the intervals left in front,
    NaN behind); scalars as `stop_cut`'s arguments [rad, rad/s, rad/s², rad/s³, s].
    Returns whether any is left."""
    c1 = 6.0 / tau
    drift = w_a * tau                            # `stopping._alpha_star`'s scalar terms
    accel = 0.5 * a_a * tau * tau
    E = 0.0 - w_a - a_a * tau
    b = 1.0 / c1
    rest = v_lo <= 0.0 <= v_hi                   # the stop ends at ω = 0: it must be in Ω2
    for p in range(phi2.shape[0]):
        D = phi2[p] - theta - drift - accel
        c0 = a_a + (6.0 * E * tau - 12.0 * D) / (tau * tau)     # α* at ω2 = 0, eq. (59)
        w0 = -c0 / c1
        if rest:
            band[p, 0] = _np_max(_np_max(v_lo, _velocity_root(w0, b, J, v_lo)), w0 + a_lo * b)
        else:
            band[p, 0] = math.inf
        band[p, 1] = _np_min(_np_min(v_hi, _velocity_root(w0, b, J, v_hi)), w0 + a_hi * b)
        band[p, 0] -= slack
        band[p, 1] += slack
    return _cut(r_lo, r_hi, band[:, 0], band[:, 1], lo, hi)


def stop_cut(phi2: np.ndarray, start: tuple[float, float, float], tau: float, J: float,
             velocity: tuple[float, float], acceleration: tuple[float, float], slack: float,
             r_lo: np.ndarray, r_hi: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray, bool, np.ndarray]:
    """`stopping.stoppable_space`'s band and cut in one pass: for poses with φ2 (m,) [rad],
    J2's start (θ_a, ω_a, α_a) at t_a, the swing time τ [s], the stop's jerk magnitude J
    [rad/s³], Ω2 and Ψ2 already widened by the follow-through's TOL and the band's `slack`
    [rad/s], the band [lo, hi] (m, 2) of `stopping.joint2_band` and the reachable union
    (r_lo, r_hi) (m, R) cut to it (`cut_union`). Returns (lo, hi, any left, band)."""
    r_lo = np.ascontiguousarray(r_lo, float)
    r_hi = np.ascontiguousarray(r_hi, float)
    lo, hi = np.empty(r_lo.shape), np.empty(r_lo.shape)
    band = np.empty((r_lo.shape[0], 2))
    kept = _stop_cut(np.ascontiguousarray(phi2, float), float(start[0]), float(start[1]),
                     float(start[2]), float(tau), float(J), float(velocity[0]),
                     float(velocity[1]), float(acceleration[0]), float(acceleration[1]),
                     float(slack), r_lo, r_hi, lo, hi, band)
    return lo, hi, bool(kept), band


@njit(cache=True)
def _columns(r1lo, r1hi, k1, k2, u_on, u_o, J, n, r_o, out):
    for p in range(out.shape[0]):
        a, b, empty = math.inf, -math.inf, True      # the hull of joint 1's reachable set
        for r in range(r1lo.shape[1]):
            lo, hi = r1lo[p, r], r1hi[p, r]
            if lo <= hi:
                empty = False
            if not math.isnan(lo) and lo < a:    # the first on ties, as np.nanmin
                a = lo
            if not math.isnan(hi) and hi > b:
                b = hi
        out[p, 0], out[p, 1] = (math.nan, math.nan) if empty else (a, b)
        out[p, 2], out[p, 3], out[p, 4] = k1[p], k2[p], u_on[p]
        out[p, 5], out[p, 6] = u_o[p, 0], u_o[p, 1]
        out[p, 7], out[p, 8], out[p, 9], out[p, 10] = J[p, 0, 0], J[p, 0, 1], J[p, 1, 0], J[p, 1, 1]
        out[p, 11], out[p, 12] = n[p, 0], n[p, 1]
        out[p, 13], out[p, 14] = n[p, 1], -n[p, 0]   # t̂ × n̂ = 1
        out[p, 15], out[p, 16] = r_o[p, 0], r_o[p, 1]


def pose_columns(reach1_lo: np.ndarray, reach1_hi: np.ndarray, k1: np.ndarray,
                 k2: np.ndarray, u_on: np.ndarray, u_o: np.ndarray, J: np.ndarray,
                 n: np.ndarray, r_o: np.ndarray) -> np.ndarray:
    """The per-pose quantities of `cells.pack_poses` as one (m, 17) array in one pass: ζ_a,
    ζ_b (the hull of joint 1's reachable set (m, R) per pose, NaN where empty, as
    `IntervalUnion.bounds`), k1, k2 of (54) [m/rad], n̂ᵀu_o [m/s], u_o (2) [m/s], J (4)
    [m/rad], n̂ (2), t̂ = (n̂_y, −n̂_x), r_o (2) [m]."""
    c = np.ascontiguousarray
    out = np.empty((k1.shape[0], 17))
    _columns(c(reach1_lo, float), c(reach1_hi, float), c(k1, float), c(k2, float),
             c(u_on, float), c(u_o, float), c(J, float), c(n, float), c(r_o, float), out)
    return out
