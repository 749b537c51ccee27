"""The arm-side check compiled (numba): extremes and drive torques of a motion in one pass.

Same quantities as `wambat.link.safety`'s NumPy method, by a third route, so the server's
check costs tens of microseconds rather than a millisecond:

- extremes of each quartic piece's angle, velocity, acceleration and jerk on [0, L]: the
  stationary points of a polynomial f are the roots of f', found interval by interval — f'
  is monotone between the roots of f'' (themselves found the same way from f''', which is
  linear), so each monotone interval holds at most one root, bracketed by a sign change and
  bisected to machine precision. No closed-form root formula is used;
- torques at the given times: τ = M(φ) φ̈ + C(φ, φ̇) φ̇ + g(φ) of the planar arm (the
  Lagrangian of `wambat.model.arm.planar`, eq. (55)), plus the drives' I_a φ̈ + b φ̇.

Tested against the NumPy method and against `Arm.inverse_dynamics`.
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["first_violation", "planar_parameters", "ranges_and_torques",
           "ranges_and_torques_at_ticks", "tick_times"]

BISECTIONS = 80          # halvings of a bracket (far below double precision of any [0, L])


def planar_parameters(planar) -> np.ndarray:
    """(10,) the inertial figures the kernel needs, from a `PlanarModel` (`arm.planar`)."""
    p = planar
    return np.array([p.l1, p.m1, p.r1, p.beta1, p.inertia1, p.m2, p.r2, p.beta2,
                     p.inertia2, p.gravity], dtype=float)


@numba.njit(cache=True, nogil=True)
def _horner(c, n, s):
    """Value at s of the polynomial with coefficients c[0..n-1] (low to high)."""
    v = 0.0
    for i in range(n - 1, -1, -1):
        v = v * s + c[i]
    return v


@numba.njit(cache=True, nogil=True)
def _roots_between(c, n, cuts, m, L, out):
    """Roots in (0, L) of the polynomial c[0..n-1], given the m sorted roots `cuts` of its
    derivative (f monotone between them): one bisection per sign change. Returns count."""
    count = 0
    a = 0.0
    for i in range(m + 1):
        b = cuts[i] if i < m else L
        if b <= a:
            continue
        fa, fb = _horner(c, n, a), _horner(c, n, b)
        if fa == 0.0 and a > 0.0:
            out[count] = a
            count += 1
        elif fa * fb < 0.0:
            lo, hi = a, b
            for _ in range(BISECTIONS):
                mid = 0.5 * (lo + hi)
                fm = _horner(c, n, mid)
                if (fm < 0.0) == (fa < 0.0):
                    lo = mid
                else:
                    hi = mid
                if hi - lo <= 0.0:
                    break
            out[count] = 0.5 * (lo + hi)
            count += 1
        a = b
    return count


@numba.njit(cache=True, nogil=True)
def _extend(lo, hi, q, j, v):
    """Widen [lo, hi][q, j] to hold v; a NaN v makes both NaN (then no limit check passes)."""
    if not v >= lo[q, j]:
        lo[q, j] = v
    if not v <= hi[q, j]:
        hi[q, j] = v


@numba.njit(cache=True, nogil=True)
def _piece_ranges(c, L, lo, hi, joint):
    """Update lo, hi (4, 2) with one joint's quartic c (5,) on [0, L]."""
    d = np.zeros((5, 5))                   # d[r]: coefficients of the r-th derivative
    for i in range(5):
        d[0, i] = c[i]
    for r in range(1, 5):
        for i in range(5 - r):
            d[r, i] = d[r - 1, i + 1] * (i + 1)
    # roots of the 3rd derivative (linear), then the 2nd (≤ 2), then the 1st (≤ 3)
    r3 = np.zeros(1)
    m3 = _roots_between(d[3], 2, np.zeros(0), 0, L, r3)
    r2 = np.zeros(2)
    m2 = _roots_between(d[2], 3, r3, m3, L, r2)
    r1 = np.zeros(3)
    m1 = _roots_between(d[1], 4, r2, m2, L, r1)
    stationary = (r1, r2, r3)
    counts = (m1, m2, m3)
    for q in range(4):
        n = 5 - q
        for s in (0.0, L):
            _extend(lo, hi, q, joint, _horner(d[q], n, s))
        if q < 3:
            roots = stationary[q]
            for i in range(counts[q]):
                _extend(lo, hi, q, joint, _horner(d[q], n, roots[i]))


@numba.njit(cache=True, nogil=True)
def ranges_and_torques(coefficients, breaks, times, params, armature, viscous):
    """(5, 2) min and max of angle, velocity, acceleration, jerk over the motion and of the
    drive torque at `times` (local to the motion's start, ascending) [SI units].

    coefficients: (k, 2, 5) pieces; breaks: (k + 1,); params: `planar_parameters`;
    armature, viscous: (2,) drive terms.
    """
    lo = np.full((5, 2), np.inf)
    hi = np.full((5, 2), -np.inf)
    k = coefficients.shape[0]
    for p in range(k):
        L = breaks[p + 1] - breaks[p]
        for j in range(2):
            _piece_ranges(coefficients[p, j], L, lo, hi, j)
    l1, m1, r1, beta1, inertia1, m2, r2, beta2, inertia2, g = params[:10]
    m22 = inertia2 + m2 * r2 * r2
    base11 = inertia1 + m1 * r1 * r1 + m22 + m2 * l1 * l1
    cb1, sb1 = np.cos(beta1), np.sin(beta1)
    piece = 0
    for t in times:
        while piece < k - 1 and t >= breaks[piece + 1]:
            piece += 1
        s = min(max(t, 0.0), breaks[k]) - breaks[piece]
        a = coefficients[piece, 0]
        b = coefficients[piece, 1]
        th1 = (((a[4] * s + a[3]) * s + a[2]) * s + a[1]) * s + a[0]
        th2 = (((b[4] * s + b[3]) * s + b[2]) * s + b[1]) * s + b[0]
        w1 = ((4.0 * a[4] * s + 3.0 * a[3]) * s + 2.0 * a[2]) * s + a[1]
        w2 = ((4.0 * b[4] * s + 3.0 * b[3]) * s + 2.0 * b[2]) * s + b[1]
        al1 = (12.0 * a[4] * s + 6.0 * a[3]) * s + 2.0 * a[2]
        al2 = (12.0 * b[4] * s + 6.0 * b[3]) * s + 2.0 * b[2]
        rel = th2 + beta2                                       # eq. (55)'s angle of body 2
        cr, sr = np.cos(rel), np.sin(rel)
        c1, s1 = np.cos(th1), np.sin(th1)          # cos(th1 + x) by the addition theorem
        m11 = base11 + 2.0 * m2 * l1 * r2 * cr
        m12 = m22 + m2 * l1 * r2 * cr
        h = m2 * l1 * r2 * sr
        g2 = g * m2 * r2 * (c1 * cr - s1 * sr)
        g1 = g * (m1 * r1 * (c1 * cb1 - s1 * sb1) + m2 * l1 * c1) + g2
        tau1 = m11 * al1 + m12 * al2 - h * (2.0 * w1 * w2 + w2 * w2) + g1
        tau2 = m12 * al1 + m22 * al2 + h * w1 * w1 + g2
        _extend(lo, hi, 4, 0, tau1 + armature[0] * al1 + viscous[0] * w1)
        _extend(lo, hi, 4, 1, tau2 + armature[1] * al2 + viscous[1] * w2)
    return lo, hi


@numba.njit(cache=True, nogil=True)
def tick_times(t0, end, period):
    """The control ticks within [t0, end] (multiples of `period`), with t0 and end
    themselves, local to t0 [s]: the same numbers as `safety._tick_times` − t0."""
    first = np.ceil(t0 / period) * period
    n = max(int(np.floor((end - first) / period)) + 1, 0)
    out = np.empty(n + 2)
    out[0] = t0 - t0
    for i in range(n):
        out[i + 1] = (first + period * i) - t0
    out[n + 1] = end - t0
    return out


@numba.njit(cache=True, nogil=True)
def ranges_and_torques_at_ticks(coefficients, breaks, t0, period, params, armature, viscous):
    """`ranges_and_torques` at the motion's control ticks (`tick_times`), in one call: the
    motion starts at arm time t0 [s] and lasts breaks[-1]."""
    times = tick_times(t0, t0 + breaks[-1], period)
    return ranges_and_torques(coefficients, breaks, times, params, armature, viscous)


@numba.njit(cache=True, nogil=True)
def first_violation(lo, hi, limit_lo, limit_hi, tol):
    """The first (quantity, joint) of lo, hi (q, 2) outside [limit_lo − tol, limit_hi + tol]
    as 4 q + 2 joint + (0: the maximum, 1: the minimum), or −1 if none (a NaN is outside)."""
    for q in range(lo.shape[0]):
        for j in range(2):
            if not hi[q, j] <= limit_hi[q, j] + tol:
                return 4 * q + 2 * j
            if not lo[q, j] >= limit_lo[q, j] - tol:
                return 4 * q + 2 * j + 1
    return -1
