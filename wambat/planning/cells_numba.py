"""The compiled twin of `wambat.planning.cells` (numba, cache=True): one loop over the cells.

Same arguments and the same numbers as the NumPy reference (the tests compare both); per cell
the l + 1 points of step 2(b) are evaluated in order and the loop stops at the first bracket
of a sign change, so a cell costs a few hundred flops instead of ~30 array passes.

A cell whose points cannot reach the table's slowest target speed is answered without its
points (`_too_slow`, reason 3, the answer its points would give): every point's v⁻ lies on
the segment v⁻(ω1) = u_o − J (ω1, ω2), ω1 ∈ [ζ_a, ζ_b], at a speed s ∈ [s_min, s_max] (the
segment's distance from the origin and its farther end) and a direction between the ends'
(a point moving on a line turns monotonically; all directions where an end does not approach;
the ends' directions by a polynomial atan2 widened by twice its error, `_direction_range`);
its v⁺ = v_o + s ((1 − f) Î_i + f Î_{i+1}) / m_o, eq. (6), is a convex combination of
v_o + s Î_i / m_o over those table nodes, and each norm is convex in s, so ‖v⁺‖ ≤ the largest
‖v_o + s Î_i / m_o‖ over the nodes and s ∈ {s_min, s_max}. Below the smallest finite v* of
the table every point's g = ‖v⁺‖ − v*(α, ω⁺) is negative, −∞ or NaN: no sign change. The
bound is used when the caller passes that speed (`star_min`; NaN: never), as the wrappers
below do; the points of the other cells are evaluated as before (the same numbers).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from wambat.planning.cells import APPROACH_MARGIN

CACHED = 6   # per point of the range pass: v⁺_x, v⁺_y, ω⁺, valid, launch angle α (NaN:
             # below the range's top, not solved), ‖v⁺‖
BELOW_SLACK = 1e-9   # relative: a point is below the launch angles' top by more than this
BOUND_SLACK = 1e-9   # relative: the speed bound below exceeds every point's ‖v⁺‖ by this

__all__ = ["bracket", "cell", "cells_with_ranges", "feasible_cells", "flat_arguments",
           "point_ranges", "sample_ranges", "solve_cells", "star_floor"]


@njit(cache=True, error_model="numpy", inline="always")
def _in_union(lo, hi, p, x):
    for r in range(lo.shape[1]):
        if lo[p, r] <= x <= hi[p, r]:
            return True
    return False


@njit(cache=True, error_model="numpy", inline="always")
def _zeta(P, p, w2):
    """Step 2(a): [ζ_a, ζ_b] at pose p for ω2 (NaN, NaN when (55) never holds)."""
    lo, hi, k1, k2, u_on = P[p, 0], P[p, 1], P[p, 2], P[p, 3], P[p, 4]
    if k1 == 0.0:
        if not (k2 * w2 > u_on + APPROACH_MARGIN):
            return math.nan, math.nan
        return lo, hi
    bound = (u_on - k2 * w2 + APPROACH_MARGIN) / k1                        # eq. (55)
    if k1 > 0.0:
        lo = bound if (math.isnan(lo) or bound > lo) else lo                # np.fmax
    else:
        hi = bound if (math.isnan(hi) or bound < hi) else hi                # np.fmin
    return lo, hi


@njit(cache=True, error_model="numpy", inline="always")
def _after(P, unit, vox, voy, omega_o, mass, sigma, p, w1, w2):
    """(v⁺_x, v⁺_y, ω⁺, valid) by the impulse table, eqs. (2), (52), (6), (7)."""
    vx = P[p, 5] - (P[p, 7] * w1 + P[p, 8] * w2)
    vy = P[p, 6] - (P[p, 9] * w1 + P[p, 10] * w2)
    vn = P[p, 11] * vx + P[p, 12] * vy
    vt = P[p, 13] * vx + P[p, 14] * vy
    speed = math.sqrt(vn * vn + vt * vt)                     # ‖v⁻‖
    D = unit.shape[1]
    x = (math.atan2(vn, vt) + math.pi) * (D - 1) / math.pi
    x = min(max(x, 0.0), D - 1.0)
    i0 = min(int(math.floor(x)), D - 2)
    f = x - i0
    ix = speed * ((1 - f) * unit[p, i0, 0] + f * unit[p, i0 + 1, 0])
    iy = speed * ((1 - f) * unit[p, i0, 1] + f * unit[p, i0 + 1, 1])
    valid = vn < 0.0 and math.isfinite(ix) and math.isfinite(iy)
    return (vox + ix / mass, voy + iy / mass,
            omega_o + (P[p, 15] * iy - P[p, 16] * ix) / sigma, valid)


@njit(cache=True, error_model="numpy", inline="always")
def _index(xp, x):
    """np.interp(x, xp, arange(len(xp))) for increasing xp."""
    k = xp.shape[0]
    if x <= xp[0]:
        return 0.0
    if x >= xp[k - 1]:
        return k - 1.0
    j = 0
    while xp[j + 1] < x:
        j += 1
    return j + (x - xp[j]) / (xp[j + 1] - xp[j])


@njit(cache=True, error_model="numpy", inline="always")
def _residual(alpha_t, spin_t, star_t, sight, vx, vy, w):
    """The task table's g = ‖v⁺‖ − v*(α, ω⁺) (NaN outside the table, −inf below sight)."""
    return _residual_at(alpha_t, spin_t, star_t, sight, vx, math.atan2(vy, vx),
                        math.sqrt(vx * vx + vy * vy), w)


@njit(cache=True, error_model="numpy", inline="always")
def _residual_at(alpha_t, spin_t, star_t, sight, vx, alpha, speed, w):
    """`_residual` with the launch angle α = atan2(v_y, v_x) and ‖v⁺‖ given."""
    A, S = alpha_t.shape[0], spin_t.shape[0]
    if not (w >= spin_t[0] - 1e-9 and w <= spin_t[S - 1] + 1e-9 and alpha <= alpha_t[A - 1]):
        return math.nan
    if vx <= 0.0:
        return math.nan
    if alpha <= sight:
        return -math.inf
    a = _index(alpha_t, alpha)
    s = _index(spin_t, w) if S > 1 else 0.0
    i0 = min(max(int(math.floor(a)), 0), A - 2)
    j0 = min(max(int(math.floor(s)), 0), max(S - 2, 0))
    fa, fs = a - i0, s - j0
    j1 = min(j0 + 1, S - 1)
    star = ((1 - fa) * (1 - fs) * star_t[i0, j0] + fa * (1 - fs) * star_t[i0 + 1, j0]
            + (1 - fa) * fs * star_t[i0, j1] + fa * fs * star_t[i0 + 1, j1])
    return speed - star


@njit(cache=True, error_model="numpy", inline="always")
def _direction(P, D, p, vx, vy):
    """The impulse table's fractional index (θ + π)(D − 1)/π of v⁻ = (vx, vy) at pose p, as
    `_after` computes it, and whether v⁻ approaches (v_n⁻ < 0)."""
    vn = P[p, 11] * vx + P[p, 12] * vy
    vt = P[p, 13] * vx + P[p, 14] * vy
    x = (math.atan2(vn, vt) + math.pi) * (D - 1) / math.pi
    return min(max(x, 0.0), D - 1.0), vn < 0.0


ATAN_ERROR = 2.5e-4   # [rad] above `_atan2_near`'s largest error, 2.03e-4 (sampled by its test)


@njit(cache=True, error_model="numpy", inline="always")
def _atan2_near(y, x):
    """atan2(y, x) to within ATAN_ERROR rad without libm's atan2, for the node range of a
    bound (never for a value the answers use): atan r ≈ r + r³ (c1 + r² (c2 + r² c3)) on
    the octant's ratio r ∈ [0, 1] (largest error 2.03e-4 rad, measured), then the
    octant's symmetries."""
    ax, ay = abs(x), abs(y)
    big, small = max(ax, ay), min(ax, ay)
    r = small / big if big > 0.0 else 0.0
    q = r * r
    a = ((-0.0464964749 * q + 0.15931422) * q - 0.327622764) * q * r + r
    if ay > ax:
        a = 0.5 * math.pi - a
    if x < 0.0:
        a = math.pi - a
    return -a if y < 0.0 else a


@njit(cache=True, error_model="numpy", inline="always")
def _direction_range(P, D, p, vx, vy):
    """(lo, hi, approaching): `_direction`'s index of v⁻ = (vx, vy) lies in [lo, hi] (by
    `_atan2_near`, widened by its error), and v⁻ approaches (v_n⁻ < 0, exact)."""
    vn = P[p, 11] * vx + P[p, 12] * vy
    vt = P[p, 13] * vx + P[p, 14] * vy
    theta = _atan2_near(vn, vt)
    scale = (D - 1) / math.pi
    lo = (theta - 2.0 * ATAN_ERROR + math.pi) * scale
    hi = (theta + 2.0 * ATAN_ERROR + math.pi) * scale
    return min(max(lo, 0.0), D - 1.0), min(max(hi, 0.0), D - 1.0), vn < 0.0


@njit(cache=True, error_model="numpy")
def _too_slow(P, unit, vox, voy, mass, p, lo, hi, w2, star_min):
    """True when no point of the cell (pose p, ω2, ω1 ∈ [lo, hi]) can reach the speed
    star_min [m/s] (see the module docstring); False when star_min is NaN."""
    if math.isnan(star_min):
        return False
    ax = P[p, 5] - (P[p, 7] * lo + P[p, 8] * w2)                # v⁻ at ζ_a, eqs. (2), (52)
    ay = P[p, 6] - (P[p, 9] * lo + P[p, 10] * w2)
    bx = P[p, 5] - (P[p, 7] * hi + P[p, 8] * w2)                # at ζ_b
    by = P[p, 6] - (P[p, 9] * hi + P[p, 10] * w2)
    D = unit.shape[1]
    a_lo, a_hi, in_a = _direction_range(P, D, p, ax, ay)
    b_lo, b_hi, in_b = _direction_range(P, D, p, bx, by)
    first, last = 0, D - 1                      # the nodes the points' lookups can use
    if in_a and in_b:                           # one margin node each side for rounding
        first = max(int(math.floor(min(a_lo, b_lo))) - 1, 0)
        last = min(int(math.floor(max(a_hi, b_hi))) + 2, D - 1)
    dx, dy = bx - ax, by - ay
    length = dx * dx + dy * dy
    t = 0.0 if length == 0.0 else min(max(-(ax * dx + ay * dy) / length, 0.0), 1.0)
    s_min = math.sqrt((ax + t * dx) ** 2 + (ay + t * dy) ** 2)
    s_max = max(math.sqrt(ax * ax + ay * ay), math.sqrt(bx * bx + by * by))
    top = 0.0
    for i in range(first, last + 1):
        ux, uy = unit[p, i, 0] / mass, unit[p, i, 1] / mass
        for s in (s_min, s_max):
            q = (vox + s * ux) ** 2 + (voy + s * uy) ** 2
            if q > top:                         # NaN nodes: no valid impact uses them
                top = q
    return math.sqrt(top) * (1.0 + BOUND_SLACK) < star_min


@njit(cache=True, error_model="numpy", inline="always")
def _frac(j, n):
    """np.linspace(0, 1, n + 1)[j]."""
    return 1.0 if j == n else j * (1.0 / n)


@njit(cache=True, error_model="numpy", inline="always")
def _sign(x):
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


@njit(cache=True, error_model="numpy")
def bracket(P, r1lo, r1hi, r2lo, r2hi, unit, vox, voy, omega_o, mass, sigma,
            alpha_t, spin_t, star_t, sight, n, p, w2, cached=None, k=0, seen=None,
            star_min=math.nan):
    """(reason, a, b, g(a), g(b)) of one cell (pose p, ω2): reason 0 with the first bracket
    [a, b] of a sign change of the tabulated g among the l + 1 points, 1 ω2 unreachable,
    2 [ζ_a, ζ_b] empty, 3 no bracket. `cached` (K, n+1, CACHED): the points' (v⁺_x, v⁺_y,
    ω⁺, valid, α, ‖v⁺‖) from `_ranges`, row k (else solved here). `seen` (3,): the spin
    min, max and launch angle max of the valid impacts evaluated, updated in place.
    star_min: the table's smallest finite v* (`star_floor`): reason 3 without evaluating the
    points when `_too_slow` proves none reaches it (NaN: always evaluate)."""
    nan = math.nan
    if not _in_union(r2lo, r2hi, p, w2):
        return 1, nan, nan, nan, nan
    lo, hi = _zeta(P, p, w2)
    if not lo <= hi:
        return 2, nan, nan, nan, nan
    if _too_slow(P, unit, vox, voy, mass, p, lo, hi, w2, star_min):
        return 3, nan, nan, nan, nan
    g_prev, w_prev = math.nan, math.nan
    for j in range(n + 1):
        w1 = lo + (hi - lo) * _frac(j, n)
        g = math.nan
        if _in_union(r1lo, r1hi, p, w1):
            if cached is None:
                vx, vy, w, valid = _after(P, unit, vox, voy, omega_o, mass, sigma, p, w1, w2)
                if valid:
                    alpha = math.atan2(vy, vx)
                    if seen is not None:
                        seen[0], seen[1] = min(seen[0], w), max(seen[1], w)
                        seen[2] = max(seen[2], alpha)
                    g = _residual_at(alpha_t, spin_t, star_t, sight, vx, alpha,
                                     math.sqrt(vx * vx + vy * vy), w)
            elif cached[k, j, 3] > 0.0:
                alpha = cached[k, j, 4]
                if math.isnan(alpha):          # not needed by the range pass: solved here
                    alpha = math.atan2(cached[k, j, 1], cached[k, j, 0])
                g = _residual_at(alpha_t, spin_t, star_t, sight, cached[k, j, 0], alpha,
                                 cached[k, j, 5], cached[k, j, 2])
        if j > 0 and not math.isnan(g_prev) and not math.isnan(g) and (
                _sign(g_prev) != _sign(g) or g_prev == 0.0):
            return 0, w_prev, w1, g_prev, g
        g_prev, w_prev = g, w1
    return 3, nan, nan, nan, nan


@njit(cache=True, error_model="numpy")
def cell(P, r1lo, r1hi, r2lo, r2hi, unit, vox, voy, omega_o, mass, sigma,
         alpha_t, spin_t, star_t, sight, n, p, w2, cached=None, k=0, star_min=math.nan):
    """(reason, ω1) of one cell (pose p, ω2): reason 0 found (ω1 the bracket's linear
    root), else the reason of `bracket` (star_min as there)."""
    r, a, b, ga, gb = bracket(P, r1lo, r1hi, r2lo, r2hi, unit, vox, voy, omega_o, mass,
                              sigma, alpha_t, spin_t, star_t, sight, n, p, w2, cached, k,
                              None, star_min)
    if r != 0:
        return r, math.nan
    root = a + (b - a) * ga / (ga - gb)
    if not math.isfinite(root):
        root = 0.5 * (a + b)
    if math.isfinite(root):
        return 0, root
    return 3, math.nan


@njit(cache=True, error_model="numpy")
def _g(P, unit, vox, voy, omega_o, mass, sigma, alpha_t, spin_t, star_t, sight, p, w1, w2):
    """The tabulated sign test of (53) at one state (NaN where the impact is not valid)."""
    vx, vy, w, valid = _after(P, unit, vox, voy, omega_o, mass, sigma, p, w1, w2)
    if not valid:
        return math.nan
    return _residual(alpha_t, spin_t, star_t, sight, vx, vy, w)


@njit(cache=True, error_model="numpy")
def solve_cell(P, r1lo, r1hi, r2lo, r2hi, unit, vox, voy, omega_o, mass, sigma,
               alpha_t, spin_t, star_t, sight, n, p, w2, tol, max_iter):
    """(reason, ω1) of one cell with ω1 solved on the table's g to |g| ≤ tol [m/s] (step
    2(b)iii: Illinois false position in the first bracket, as `StateSpace._bisect`); reason 3
    when the iteration leaves the valid impacts or does not converge."""
    r, a, b, fa, fb = bracket(P, r1lo, r1hi, r2lo, r2hi, unit, vox, voy, omega_o, mass,
                              sigma, alpha_t, spin_t, star_t, sight, n, p, w2)
    if r != 0:
        return r, math.nan
    x, fx = (a, fa) if abs(fa) <= abs(fb) else (b, fb)
    side = 0
    for _ in range(max_iter):
        if not abs(fx) > tol:
            break
        c = b - fb * (b - a) / (fb - fa)
        if not (math.isfinite(c) and min(a, b) < c < max(a, b)):
            c = 0.5 * (a + b)
        fc = _g(P, unit, vox, voy, omega_o, mass, sigma, alpha_t, spin_t, star_t, sight,
                p, c, w2)
        x, fx = c, fc
        if math.isnan(fc):
            return 3, math.nan
        if _sign(fc) == _sign(fa):                                   # root in [c, b]
            a, fa = c, fc
            if side == 1:
                fb *= 0.5                                            # Illinois
            side = 1
        else:
            b, fb = c, fc
            if side == -1:
                fa *= 0.5
            side = -1
    if abs(fx) <= tol:
        return 0, x
    return 3, math.nan


@njit(cache=True, error_model="numpy")
def _cells(P, r1lo, r1hi, r2lo, r2hi, unit, vox, voy, omega_o, mass, sigma,
           alpha_t, spin_t, star_t, sight, pose, omega2, n, found, omega1, reason,
           star_min):
    for k in range(pose.shape[0]):
        r, w1 = cell(P, r1lo, r1hi, r2lo, r2hi, unit, vox, voy, omega_o, mass, sigma,
                     alpha_t, spin_t, star_t, sight, n, pose[k], omega2[k], None, 0, star_min)
        found[k], omega1[k], reason[k] = r == 0, w1, r


@njit(cache=True, error_model="numpy")
def _cells_cached(P, r1lo, r1hi, r2lo, r2hi, unit, vox, voy, omega_o, mass, sigma,
                  alpha_t, spin_t, star_t, sight, pose, omega2, n, found, omega1, reason,
                  cached, star_min):
    for k in range(pose.shape[0]):
        r, w1 = cell(P, r1lo, r1hi, r2lo, r2hi, unit, vox, voy, omega_o, mass, sigma,
                     alpha_t, spin_t, star_t, sight, n, pose[k], omega2[k], cached, k,
                     star_min)
        found[k], omega1[k], reason[k] = r == 0, w1, r


@njit(cache=True, error_model="numpy")
def _ranges(P, r2lo, r2hi, unit, vox, voy, omega_o, mass, sigma, pose, omega2, n, out,
            cached):
    lo_w, hi_w, top, count = math.inf, -math.inf, -math.inf, 0
    tan_top = -math.inf                        # tan(top) while top < π/2
    for k in range(pose.shape[0]):
        p, w2 = pose[k], omega2[k]
        if not _in_union(r2lo, r2hi, p, w2):
            continue
        lo, hi = _zeta(P, p, w2)
        if not lo <= hi:
            continue
        for j in range(n + 1):
            w1 = lo + (hi - lo) * _frac(j, n)
            vx, vy, w, valid = _after(P, unit, vox, voy, omega_o, mass, sigma, p, w1, w2)
            cached[k, j, 0], cached[k, j, 1], cached[k, j, 2] = vx, vy, w
            cached[k, j, 3] = 1.0 if valid else 0.0
            if valid:
                cached[k, j, 5] = math.sqrt(vx * vx + vy * vy)
                lo_w, hi_w = min(lo_w, w), max(hi_w, w)
                count += 1
                if vx > 0.0 and (top >= 0.5 * math.pi
                                 or vy < vx * tan_top - BELOW_SLACK * (vx + abs(vy))):
                    cached[k, j, 4] = math.nan     # α < top for sure: `bracket` solves it
                    continue                       # if it needs it
                alpha = math.atan2(vy, vx)
                cached[k, j, 4] = alpha
                if alpha > top:
                    top = alpha
                    tan_top = math.tan(top) if top < 0.5 * math.pi else math.inf
    out[0], out[1], out[2], out[3] = lo_w, hi_w, top, count


def flat_arguments(P, reach1_lo, reach1_hi, reach2_lo, reach2_hi, unit, obj, table, n):
    """The leading arguments of `cell` (the per-t* data, flattened to arrays and floats)."""
    v_o, omega_o, mass, sigma = obj
    alpha_t, spin_t, star_t, sight = table
    return (P, reach1_lo, reach1_hi, reach2_lo, reach2_hi, unit, float(v_o[0]),
            float(v_o[1]), float(omega_o), float(mass), float(sigma), alpha_t, spin_t, star_t,
            float(sight), int(n))


@njit(cache=True, error_model="numpy")
def _finite_min(x):
    """The smallest finite element of x (inf when none): min is exact, in any order."""
    low = math.inf
    for v in x.ravel():
        if math.isfinite(v) and v < low:
            low = v
    return low


def star_floor(star_t: np.ndarray) -> float:
    """The smallest finite target speed v* of a task table [m/s] (inf when it has none), in
    one compiled pass (`_finite_min`; the tests compare NumPy's masked minimum)."""
    return float(_finite_min(np.ascontiguousarray(star_t, float)))


def feasible_cells(P, reach1_lo, reach1_hi, reach2_lo, reach2_hi, unit, obj, table, pose,
                   omega2, n, cached=None, bound=True):
    """As `wambat.planning.cells.feasible_cells`, compiled; `cached` the points' impacts
    from `sample_ranges(..., keep=True)` for the same cells (the same numbers, not solved
    again). bound: cells proven too slow for the table are answered without their points
    (`_too_slow`: the same answer; False: every point evaluated)."""
    args = flat_arguments(P, reach1_lo, reach1_hi, reach2_lo, reach2_hi, unit, obj, table, n)
    K = pose.shape[0]
    found, omega1, reason = np.empty(K, np.bool_), np.empty(K), np.empty(K, np.int64)
    pose = np.ascontiguousarray(pose, np.int64)
    omega2 = np.ascontiguousarray(omega2, float)
    star_min = star_floor(args[13]) if bound else math.nan
    if cached is None:
        _cells(*args[:15], pose, omega2, args[15], found, omega1, reason, star_min)
    else:
        _cells_cached(*args[:15], pose, omega2, args[15], found, omega1, reason, cached,
                      star_min)
    return found, omega1, reason


def sample_ranges(P, reach2_lo, reach2_hi, unit, obj, pose, omega2, n, keep=False):
    """As `wambat.planning.cells.sample_ranges`, compiled; with keep, returns also the
    points' impacts (K, n+1, CACHED) for `feasible_cells(..., cached=)`."""
    v_o, omega_o, mass, sigma = obj
    out = np.zeros(4)
    cached = np.zeros((pose.shape[0], int(n) + 1, CACHED))
    _ranges(P, reach2_lo, reach2_hi, unit, float(v_o[0]), float(v_o[1]), float(omega_o),
            float(mass), float(sigma), np.ascontiguousarray(pose, np.int64),
            np.ascontiguousarray(omega2, float), int(n), out, cached)
    ranges = (0.0, 0.0, 0.0, 0) if out[3] == 0 else (float(out[0]), float(out[1]),
                                                      float(out[2]), int(out[3]))
    return (ranges, cached) if keep else ranges


@njit(cache=True, error_model="numpy")
def _solve_cells(P, r1lo, r1hi, r2lo, r2hi, unit, vox, voy, omega_o, mass, sigma,
                 alpha_t, spin_t, star_t, sight, pose, omega2, n, tol, max_iter, omega1,
                 reason):
    for k in range(pose.shape[0]):
        reason[k], omega1[k] = solve_cell(P, r1lo, r1hi, r2lo, r2hi, unit, vox, voy,
                                          omega_o, mass, sigma, alpha_t, spin_t, star_t,
                                          sight, n, pose[k], omega2[k], tol, max_iter)


def solve_cells(P, reach1_lo, reach1_hi, reach2_lo, reach2_hi, unit, obj, table, pose,
                omega2, n, tol, max_iter):
    """(found (K,), ω1 (K,) [rad/s], reason (K,)) as `feasible_cells`, with ω1 solved on the
    table to |g| ≤ tol [m/s] in at most `max_iter` Illinois steps (`solve_cell`)."""
    args = flat_arguments(P, reach1_lo, reach1_hi, reach2_lo, reach2_hi, unit, obj, table, n)
    K = pose.shape[0]
    omega1, reason = np.empty(K), np.empty(K, np.int64)
    _solve_cells(*args[:15], np.ascontiguousarray(pose, np.int64),
                 np.ascontiguousarray(omega2, float), args[15], float(tol), int(max_iter),
                 omega1, reason)
    return reason == 0, omega1, reason


@njit(cache=True, error_model="numpy")
def _point_ranges(P, unit, vox, voy, omega_o, mass, sigma, pose, w1, w2, out):
    lo_w, hi_w, top, count = math.inf, -math.inf, -math.inf, 0
    for k in range(pose.shape[0]):
        vx, vy, w, valid = _after(P, unit, vox, voy, omega_o, mass, sigma, pose[k], w1[k], w2[k])
        if valid:
            lo_w, hi_w = min(lo_w, w), max(hi_w, w)
            top = max(top, math.atan2(vy, vx))
            count += 1
    out[0], out[1], out[2], out[3] = lo_w, hi_w, top, count


def point_ranges(P, unit, obj, pose, omega):
    """(spin min, spin max, launch angle max, count) of the valid tabulated impacts at the
    states pose (K,), ω (K, 2) [rad/s] (no reachability test: paper mode's coarse table)."""
    v_o, omega_o, mass, sigma = obj
    out = np.zeros(4)
    omega = np.asarray(omega, float)
    _point_ranges(P, unit, float(v_o[0]), float(v_o[1]), float(omega_o), float(mass),
                  float(sigma), np.ascontiguousarray(pose, np.int64),
                  np.ascontiguousarray(omega[:, 0]), np.ascontiguousarray(omega[:, 1]), out)
    return (0.0, 0.0, 0.0, 0) if out[3] == 0 else (float(out[0]), float(out[1]),
                                                    float(out[2]), int(out[3]))


@njit(cache=True, error_model="numpy")
def _cells_seen(P, r1lo, r1hi, r2lo, r2hi, unit, vox, voy, omega_o, mass, sigma,
                alpha_t, spin_t, star_t, sight, pose, omega2, n, found, omega1, reason, seen,
                star_min):
    for k in range(pose.shape[0]):
        r, a, b, ga, gb = bracket(P, r1lo, r1hi, r2lo, r2hi, unit, vox, voy, omega_o, mass,
                                  sigma, alpha_t, spin_t, star_t, sight, n, pose[k],
                                  omega2[k], None, 0, seen, star_min)
        w1 = math.nan
        if r == 0:
            w1 = a + (b - a) * ga / (ga - gb)
            if not math.isfinite(w1):
                w1 = 0.5 * (a + b)
            if not math.isfinite(w1):
                r = 3
        found[k], omega1[k], reason[k] = r == 0, w1, r


def cells_with_ranges(P, reach1_lo, reach1_hi, reach2_lo, reach2_hi, unit, obj, table, pose,
                      omega2, n, bound=True):
    """`feasible_cells` in one pass (no range pass first), with the range (spin min, spin
    max, launch angle max, count > 0) of the valid impacts it evaluated: the cells' answer
    through a kept table is valid when that range lies in the table's (`reuse`). The cells
    that `bound` answers without their points (too slow for this table: reason 3 whatever
    their points' range) add nothing to it."""
    args = flat_arguments(P, reach1_lo, reach1_hi, reach2_lo, reach2_hi, unit, obj, table, n)
    K = pose.shape[0]
    found, omega1, reason = np.empty(K, np.bool_), np.empty(K), np.empty(K, np.int64)
    seen = np.array([math.inf, -math.inf, -math.inf])
    _cells_seen(*args[:15], np.ascontiguousarray(pose, np.int64),
                np.ascontiguousarray(omega2, float), args[15], found, omega1, reason, seen,
                star_floor(args[13]) if bound else math.nan)
    return (found, omega1, reason), (float(seen[0]), float(seen[1]), float(seen[2]),
                                     bool(seen[0] <= seen[1]))
