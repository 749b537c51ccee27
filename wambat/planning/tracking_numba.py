"""The compiled twin of `wambat.planning.tracking` (numba, cache=True): a segment's tracking of
[η_a, η_b] in one call, each cell's test by `cells_numba.cell` (the tabulated sign tests).

Same arguments and results as the NumPy reference `tracking.track_segment` (the tests compare
both); the Python loop's ~140 batched calls per cycle become one compiled call per segment.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from wambat.planning.cells_numba import cell, flat_arguments
from wambat.planning.tracking import SECTION_BITS, WINDOW

__all__ = ["track_segment"]


@njit(cache=True)
def _ok(C, p, w2):
    r, _ = cell(C[0], C[1], C[2], C[3], C[4], C[5], C[6], C[7], C[8], C[9], C[10], C[11],
                C[12], C[13], C[14], C[15], p, w2)
    return r == 0


@njit(cache=True)
def _refine(C, p, inside, outside, rounds):
    """Move the feasible end `inside` towards `outside` as far as still feasible."""
    parts = 2 ** SECTION_BITS
    for _ in range(rounds):
        new_in, new_out = inside, outside
        for j in range(1, parts):
            x = inside + (outside - inside) * (j / parts)
            if not _ok(C, p, x):
                new_out = x
                break
            new_in = x
        inside, outside = new_in, new_out
    return inside


@njit(cache=True)
def _track_bound(C, p, start, direction, step, lo, hi, rounds):
    """(found, bound): as `tracking._track_bound` (found False for its None)."""
    max_steps = int(math.ceil((hi - lo) / step)) + 1
    f0 = _ok(C, p, start)
    sign = direction if f0 else -direction
    last, k = start, 0
    while k < max_steps:
        prev = last
        for i in range(WINDOW):
            x = min(max(start + sign * step * (k + 1 + i), lo), hi)
            if _ok(C, p, x) != f0:
                feasible, infeasible = (prev, x) if f0 else (x, prev)
                return True, _refine(C, p, feasible, infeasible, rounds)
            prev = x
        last, k = prev, k + WINDOW
        if (sign > 0 and last >= hi) or (sign < 0 and last <= lo):
            break
    return f0, last if f0 else math.nan


@njit(cache=True)
def _segment(C, seg, w2lo, w2hi, step, samples, rounds, run, eta_a, eta_b, tried,
             grid_w2, grid_reason, grid_w1):
    """Fills run/eta_a/eta_b, and tried with the first intervals' cells (ω2, reason, ω1 per
    sample); returns (run length, tried count)."""
    r, t = 0, 0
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
                reason, w1 = cell(C[0], C[1], C[2], C[3], C[4], C[5], C[6], C[7], C[8], C[9],
                                  C[10], C[11], C[12], C[13], C[14], C[15], p, x)
                grid_w2[t, i], grid_reason[t, i], grid_w1[t, i] = x, reason, w1
                if reason == 0:
                    lo, hi = min(lo, x), max(hi, x)
            t += 1
            if lo <= hi:
                run[0], eta_a[0], eta_b[0], r = p, lo, hi, 1
            continue
        fa, a = _track_bound(C, p, eta_a[r - 1], -1.0, step, w2lo[p], w2hi[p], rounds)
        if not fa:
            break
        fb, b = _track_bound(C, p, eta_b[r - 1], 1.0, step, w2lo[p], w2hi[p], rounds)
        if not fb or a > b:
            break                                        # s_{j+1} is not extendable
        run[r], eta_a[r], eta_b[r] = p, a, b
        r += 1
    return r, t


def track_segment(space, seg, w2lo, w2hi, step, table):
    """As `wambat.planning.tracking.track_segment`, compiled (`table` required)."""
    P, r1lo, r1hi, r2lo, r2hi, unit, obj = space._packed
    packed_table = (np.ascontiguousarray(table.alpha, float),
                    np.ascontiguousarray(table.spin, float),
                    np.ascontiguousarray(table.speed, float), float(table.sight))
    C = flat_arguments(P, r1lo, r1hi, r2lo, r2hi, unit, obj, packed_table,
                       space.settings.omega1_intervals)
    seg = np.ascontiguousarray(seg, np.int64)
    run, tried = np.empty(seg.size, np.int64), np.empty(seg.size, np.int64)
    eta_a, eta_b = np.empty(seg.size), np.empty(seg.size)
    rounds = int(np.ceil(space.settings.boundary_bisections / SECTION_BITS))
    q = int(space.settings.omega2_samples)
    grid_w2, grid_w1 = np.empty((seg.size, q)), np.empty((seg.size, q))
    grid_reason = np.empty((seg.size, q), np.int64)
    r, t = _segment(C, seg, np.ascontiguousarray(w2lo, float),
                    np.ascontiguousarray(w2hi, float), float(step), q, rounds, run, eta_a,
                    eta_b, tried, grid_w2, grid_reason, grid_w1)
    out = (run[:r].copy(), eta_a[:r].copy(), eta_b[:r].copy()) if r else None
    reason = grid_reason[:t].ravel()
    cells = (np.repeat(tried[:t], q), grid_w2[:t].ravel(), reason == 0, grid_w1[:t].ravel(),
             reason)
    return out, cells
