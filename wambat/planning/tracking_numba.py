"""The compiled twin of `wambat.planning.tracking` (numba, cache=True): a segment's tracking of
[η_a, η_b] (Section 6, steps 2-3) in one call, the sign tests of (53) from the impulse and
task tables (the points of `cells_numba.bracket`, the same answers).

Same arguments and results as the NumPy reference `tracking.track_segment` (the tests compare
both). Two differences in the work done, not in the answer:
- a tracking step asks only whether a cell is feasible — whether any two neighbouring points
  of its l + 1 samples of ω1 over [ζ_a, ζ_b] bracket a sign change — so the pair holding the
  ω1 of the last feasible cell on that side (the root moves continuously with ω2 and s_j) is
  tested first, then every pair in order (an infeasible cell still needs all l + 1 points);
- a point whose post-impact velocity lies clearly below the line of sight to d (the table's
  g = −∞) is decided by the sign of a cross product, without the launch angle's atan2 and
  the table lookup: sin(α − α_s) ‖v⁺‖ = v⁺_y cos α_s − v⁺_x sin α_s < −`SIGHT_MARGIN` ‖v⁺‖₁
  (for v⁺_x > 0, spin inside the table) is α < α_s by far more than atan2's rounding.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from wambat.planning.cells_numba import (
    _after,
    _frac,
    _in_union,
    _residual_at,
    _sign,
    _too_slow,
    _zeta,
    flat_arguments,
    star_floor,
)
from wambat.planning.settings import SECTION_BITS, WINDOW

__all__ = ["SIGHT_MARGIN", "cell_test", "flat_tables", "track_bound", "track_segment"]

SIGHT_MARGIN = 1e-9   # relative margin of the cross-product test below the line of sight


@njit(cache=True, error_model="numpy", inline="always")
def _point(P, r1lo, r1hi, unit, vo, omega_o, mass, sigma, alpha_t, spin_t, star_t, sight,
           sight_cs, fast, p, w1, w2):
    """The tabulated residual of (53) at one state, as `cells_numba.bracket` evaluates its
    points (NaN: ω1 unreachable, no valid impact, outside the table; −inf below sight).
    vo = (v_ox, v_oy), sight_cs = (cos α_s, sin α_s), fast: the cross-product test applies."""
    if not _in_union(r1lo, r1hi, p, w1):
        return math.nan
    vx, vy, w, valid = _after(P, unit, vo[0], vo[1], omega_o, mass, sigma, p, w1, w2)
    if not valid:
        return math.nan
    if (fast and vx > 0.0 and spin_t[0] - 1e-9 <= w <= spin_t[spin_t.shape[0] - 1] + 1e-9
            and vy * sight_cs[0] - vx * sight_cs[1] < -SIGHT_MARGIN * (abs(vx) + abs(vy))):
        return -math.inf                      # below the line of sight: `_residual_at`'s −inf
    return _residual_at(alpha_t, spin_t, star_t, sight, vx, math.atan2(vy, vx),
                        math.sqrt(vx * vx + vy * vy), w)


@njit(cache=True, error_model="numpy", inline="always")
def _bracketed(a, b):
    """`cells_numba.bracket`'s rule for two neighbouring points: neither NaN, and a change of
    sign (or the first exactly zero)."""
    return not math.isnan(a) and not math.isnan(b) and (_sign(a) != _sign(b) or a == 0.0)


@njit(cache=True, error_model="numpy")
def _root(lo, hi, n, j, ga, gb):
    """`cells_numba.cell`'s answer for the bracket of samples j, j + 1 over [lo, hi]: (0, its
    linear root, or the midpoint), or (3, NaN) when neither is finite."""
    a, b = lo + (hi - lo) * _frac(j, n), lo + (hi - lo) * _frac(j + 1, n)
    root = a + (b - a) * ga / (ga - gb)
    if not math.isfinite(root):
        root = 0.5 * (a + b)
    return (0, root) if math.isfinite(root) else (3, math.nan)


@njit(cache=True, error_model="numpy", inline="always")
def cell_test(C, p, w2, hint):
    """(reason, ω1) of the cell (pose p, ω2), as `cells_numba.cell`: reason 0 when a pair of
    neighbouring samples of ω1 brackets a sign change (ω1 its linear root), 1 ω2
    unreachable, 2 [ζ_a, ζ_b] empty, 3 no bracket (also, without its points, when
    `cells_numba._too_slow` proves that none reaches the table's slowest v*: the same
    answer). With a finite `hint` (ω1 of a nearby feasible cell) the pair holding it is
    tested first, and the bracket found may be another than the first (the same reason: its
    ends are finite samples, so its root is finite); hint NaN: the pairs in order, the same
    answer and ω1 as `cell`."""
    if not _in_union(C[3], C[4], p, w2):
        return 1, math.nan
    lo, hi = _zeta(C[0], p, w2)
    if not lo <= hi:
        return 2, math.nan
    if _too_slow(C[0], C[5], C[6], C[7], C[9], p, lo, hi, w2, C[19]):
        return 3, math.nan                   # no point reaches the table's slowest v*
    P, r1lo, r1hi, unit = C[0], C[1], C[2], C[5]
    alpha_t, spin_t, star_t = C[11], C[12], C[13]
    vo, omega_o, mass, sigma, sight, n = (C[6], C[7]), C[8], C[9], C[10], C[14], C[15]
    cs, fast = (C[16], C[17]), C[18]
    h = -2                                   # the hinted pair (h, h + 1); −2: none
    gh0, gh1 = math.nan, math.nan
    if math.isfinite(hint) and hi > lo:
        h = min(max(int(math.floor((hint - lo) / (hi - lo) * n)), 0), n - 1)
        gh0 = _point(P, r1lo, r1hi, unit, vo, omega_o, mass, sigma, alpha_t, spin_t, star_t,
                     sight, cs, fast, p, lo + (hi - lo) * _frac(h, n), w2)
        gh1 = _point(P, r1lo, r1hi, unit, vo, omega_o, mass, sigma, alpha_t, spin_t, star_t,
                     sight, cs, fast, p, lo + (hi - lo) * _frac(h + 1, n), w2)
        if _bracketed(gh0, gh1):
            return _root(lo, hi, n, h, gh0, gh1)
    g_prev = math.nan
    for j in range(n + 1):
        if j == h:
            g = gh0
        elif j == h + 1:
            g = gh1
        else:
            g = _point(P, r1lo, r1hi, unit, vo, omega_o, mass, sigma, alpha_t, spin_t,
                       star_t, sight, cs, fast, p, lo + (hi - lo) * _frac(j, n), w2)
        if j > 0 and j - 1 != h and _bracketed(g_prev, g):
            return _root(lo, hi, n, j - 1, g_prev, g)
        g_prev = g
    return 3, math.nan


@njit(cache=True, error_model="numpy")
def _refine(C, p, inside, outside, rounds, hint):
    """Move the feasible end `inside` towards `outside` as far as still feasible, by
    `SECTION_BITS`-bit sections (`tracking._refine`); returns (bound, hint)."""
    parts = 2 ** SECTION_BITS
    for _ in range(rounds):
        new_in, new_out = inside, outside
        for j in range(1, parts):
            x = inside + (outside - inside) * (j / parts)
            r, w1 = cell_test(C, p, x, hint)
            if r != 0:
                new_out = x
                break
            new_in, hint = x, w1
        inside, outside = new_in, new_out
    return inside, hint


@njit(cache=True, error_model="numpy")
def track_bound(C, p, start, direction, step, lo, hi, rounds, hint):
    """(found, bound, hint) as `tracking._track_bound` (found False for its None): the bound
    of the feasible ω2 at pose p nearest `start` on the side `direction` (−1 η_a, +1 η_b),
    by stepping outwards while feasible (inwards until feasible) and refining the last step."""
    max_steps = int(math.ceil((hi - lo) / step)) + 1
    r, w1 = cell_test(C, p, start, hint)
    f0 = r == 0
    if f0:
        hint = w1
    sign = direction if f0 else -direction
    last, k = start, 0
    while k < max_steps:
        prev = last
        for i in range(WINDOW):
            x = min(max(start + sign * step * (k + 1 + i), lo), hi)
            r, w1 = cell_test(C, p, x, hint)
            ok = r == 0
            if ok:
                hint = w1
            if ok != f0:
                feasible_end, infeasible_end = (prev, x) if f0 else (x, prev)
                b, hint = _refine(C, p, feasible_end, infeasible_end, rounds, hint)
                return True, b, hint
            prev = x
        last, k = prev, k + WINDOW
        if (sign > 0 and last >= hi) or (sign < 0 and last <= lo):
            break
    return f0, last if f0 else math.nan, hint


@njit(cache=True, error_model="numpy")
def segment(C, seg, w2lo, w2hi, step, samples, rounds, run, eta_a, eta_b, tried, t,
            grid_w2, grid_reason, grid_w1):
    """One segment's tracking: fills run/eta_a/eta_b from 0, and tried/grid_* (the first
    intervals' cells: ω2, reason, ω1 per sample) from row t; returns (run length, next t)."""
    hint_a, hint_b = math.nan, math.nan
    r = 0
    for jj in range(seg.shape[0]):
        p = seg[jj]
        if not (w2lo[p] <= w2hi[p]):
            if r:
                break
            continue
        if r == 0:                                                        # steps 2-3
            tried[t] = p
            grid = np.linspace(w2lo[p], w2hi[p], samples)
            lo, hi = math.inf, -math.inf
            for i in range(samples):
                x = grid[i]
                reason, w1 = cell_test(C, p, x, math.nan)
                grid_w2[t, i], grid_reason[t, i], grid_w1[t, i] = x, reason, w1
                if reason == 0:
                    if x < lo:
                        lo, hint_a = x, w1
                    if x > hi:
                        hi, hint_b = x, w1
            t += 1
            if lo <= hi:
                run[0], eta_a[0], eta_b[0], r = p, lo, hi, 1
            continue
        fa, a, hint_a = track_bound(C, p, eta_a[r - 1], -1.0, step, w2lo[p], w2hi[p], rounds,
                                    hint_a)
        if not fa:
            break
        fb, b, hint_b = track_bound(C, p, eta_b[r - 1], 1.0, step, w2lo[p], w2hi[p], rounds,
                                    hint_b)
        if not fb or a > b:
            break                                        # s_{j+1} is not extendable
        run[r], eta_a[r], eta_b[r] = p, a, b
        r += 1
    return r, t


def flat_tables(space, table) -> tuple:
    """The arguments C of `cell_test` at this t*: `cells_numba.flat_arguments` of the state
    space's packed poses and the task `table` (16 items), then cos α_s, sin α_s of the line
    of sight, whether the cross-product test applies (|α_s| < π/2, α_s ≤ the table's
    largest launch angle, so that every point below sight is the table's −∞), and the
    table's smallest finite v* (`cells_numba.star_floor`, for `_too_slow`)."""
    P, r1lo, r1hi, r2lo, r2hi, unit, obj = space._packed
    c = np.ascontiguousarray
    packed_table = (c(table.alpha, float), c(table.spin, float), c(table.speed, float),
                    float(table.sight))
    sight = float(table.sight)
    fast = bool(abs(sight) < 0.5 * math.pi and sight <= float(table.alpha[-1]))
    return flat_arguments(P, r1lo, r1hi, r2lo, r2hi, unit, obj, packed_table,
                          space.settings.omega1_intervals) + (
        math.cos(sight), math.sin(sight), fast, star_floor(packed_table[2]))


def track_segment(space, seg, w2lo, w2hi, step, table):
    """As `wambat.planning.tracking.track_segment`, compiled (`table` required)."""
    C = flat_tables(space, table)
    seg = np.ascontiguousarray(seg, np.int64)
    run, tried = np.empty(seg.size, np.int64), np.empty(seg.size, np.int64)
    eta_a, eta_b = np.empty(seg.size), np.empty(seg.size)
    rounds = int(np.ceil(space.settings.boundary_bisections / SECTION_BITS))
    q = int(space.settings.omega2_samples)
    grid_w2, grid_w1 = np.empty((seg.size, q)), np.empty((seg.size, q))
    grid_reason = np.empty((seg.size, q), np.int64)
    r, t = segment(C, seg, np.ascontiguousarray(w2lo, float),
                   np.ascontiguousarray(w2hi, float), float(step), q, rounds, run, eta_a,
                   eta_b, tried, 0, grid_w2, grid_reason, grid_w1)
    out = (run[:r].copy(), eta_a[:r].copy(), eta_b[:r].copy()) if r else None
    reason = grid_reason[:t].ravel()
    cells = (np.repeat(tried[:t], q), grid_w2[:t].ravel(), reason == 0, grid_w1[:t].ravel(),
             reason)
    return out, cells
