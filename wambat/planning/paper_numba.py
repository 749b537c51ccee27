"""Paper mode's search at one t* in one compiled call (numba, cache=True): Section 6 steps 1-3
over every segment and the choice (65).

One call does what `search.paper_search` does with the NumPy reference `tracking.py` one
segment and one bound at a time: step 1's ranges of ω2 (the hull of joint 2's reachable set
per pose, as `StateSpace.omega2_range`), for each segment the first intervals (step 2 on
`omega2_samples` values of ω2 at each s_j until one admits a feasible state) and the
tracking of [η_a, η_b] along the following s_j (`tracking_numba`: stepping and 3-bit
sections, the hinted cell tests), the run's area in the (φ1, ω2) plane, the longest run
(the first of equal length), and for its median sample i the three candidates of (65) —
the middle of [η_{i,a}, η_{i,b}], then η_{i,a}, η_{i,b} (footnote 11: the middle need not be
feasible) — each with ω1 solved on the task table (step 2(b)iii, `cells_numba.solve_cell`,
to `TABLE_TOLERANCE`). The caller solves the chosen ω1 again with the predictor
(`StateSpace.refine`), which stays outside: it is the flight model's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from wambat.planning.cells_numba import BELOW_SLACK, _after, solve_cell
from wambat.planning.settings import SECTION_BITS
from wambat.planning.tracking_numba import flat_tables, segment

__all__ = ["Candidate", "PaperPass", "coarse_ranges", "paper_pass"]

REASONS = 4   # cell reasons: 0 found, 1 ω2 unreachable, 2 [ζ_a, ζ_b] empty, 3 no bracket


@dataclass(frozen=True)
class Candidate:
    """One state (65) offers: pose index, ω2 [rad/s], whether ω1 solved on the table, ω1."""

    pose: int
    omega2: float
    found: bool
    omega1: float


@dataclass(frozen=True)
class PaperPass:
    """What one t*'s compiled search found."""

    runs: tuple[tuple[np.ndarray, np.ndarray, np.ndarray], ...]   # (poses, η_a, η_b) (r,)
    cells: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]  # first intervals (K,):
    #                                                 pose, ω2, found, ω1 (NaN: not found)
    reason_counts: dict[int, int]     # cell reason -> count over the first intervals
    area: float                       # [rad²/s] Σ over runs of φ1 width × (η_b − η_a)
    candidates: tuple[Candidate, ...]  # (65)'s middle, η_a, η_b of the longest run; () none


@njit(cache=True, error_model="numpy")
def _hull(lo, hi, out_lo, out_hi):
    """Step 1: (m,) hull of each pose's union of intervals (lo, hi) (m, R); NaN where empty
    (`IntervalUnion.bounds`)."""
    for p in range(lo.shape[0]):
        a, b, empty = math.inf, -math.inf, True
        for r in range(lo.shape[1]):
            if lo[p, r] <= hi[p, r]:
                empty = False
            if not math.isnan(lo[p, r]):
                a = min(a, lo[p, r])
            if not math.isnan(hi[p, r]):
                b = max(b, hi[p, r])
        out_lo[p], out_hi[p] = (math.nan, math.nan) if empty else (a, b)


@njit(cache=True, error_model="numpy")
def _run_area(phi1, poses, a, b):
    """Σ_i w_i (b_i − a_i) [rad²/s] with w_i the φ1 width pose i stands for: half the gaps to
    its neighbours (`search._phi1_spacing`; 0 for a run of one pose)."""
    r = poses.shape[0]
    if r < 2:
        return 0.0
    total = 0.0
    for i in range(r):
        left = abs(phi1[poses[max(i, 1)]] - phi1[poses[max(i, 1) - 1]])
        right = abs(phi1[poses[min(i + 1, r - 1)]] - phi1[poses[min(i + 1, r - 1) - 1]])
        total += 0.5 * (left + right) * (b[i] - a[i])
    return total


@njit(cache=True, error_model="numpy")
def _search(C, segs, offsets, phi1, step, samples, rounds, tol, max_iter, w2lo, w2hi,
            run_pose, run_a, run_b, run_len, tried, grid_w2, grid_reason, grid_w1, cand,
            counts):
    """Steps 1-3 over every segment (segs[offsets[k]:offsets[k+1]]) and (65)'s candidates
    (cand (3, 4): pose, ω2, reason, ω1); returns (first-interval rows, area)."""
    _hull(C[3], C[4], w2lo, w2hi)
    t, area, best, best_len = 0, 0.0, -1, 0
    for k in range(offsets.shape[0] - 1):
        o0, o1 = offsets[k], offsets[k + 1]
        t0 = t
        r, t = segment(C, segs[o0:o1], w2lo, w2hi, step, samples, rounds, run_pose[o0:o1],
                       run_a[o0:o1], run_b[o0:o1], tried, t, grid_w2, grid_reason, grid_w1)
        run_len[k] = r
        for i in range(t0, t):
            for j in range(samples):
                counts[grid_reason[i, j]] += 1
        if r:
            area += _run_area(phi1, run_pose[o0:o0 + r], run_a[o0:o0 + r], run_b[o0:o0 + r])
        if r > best_len:
            best, best_len = k, r
    for c in range(3):
        cand[c, 2] = -1.0                                    # no candidate
    if best >= 0:
        i = offsets[best] + best_len // 2                    # i = j + ⌊l/2⌋
        p = run_pose[i]
        a, b = run_a[i], run_b[i]
        for c, w2 in enumerate((0.5 * (a + b), a, b)):       # eq. (65), then footnote 11
            reason, w1 = solve_cell(C[0], C[1], C[2], C[3], C[4], C[5], C[6], C[7], C[8],
                                    C[9], C[10], C[11], C[12], C[13], C[14], C[15], p, w2,
                                    tol, max_iter)
            cand[c, 0], cand[c, 1], cand[c, 2], cand[c, 3] = p, w2, reason, w1
    return t, area


def paper_pass(space, table, tol: float, max_iter: int) -> PaperPass:
    """Section 6 steps 1-3 and (65)'s candidates at the t* of `space` (a `StateSpace`), the
    sign tests of (53) from the task `table` and the impulse table; ω1 of the candidates
    solved on the table to |g| ≤ tol [m/s] in at most `max_iter` iterations."""
    s = space.settings
    C = flat_tables(space, table)
    segments = space.poses.segments
    sizes = np.array([seg.size for seg in segments], np.int64)
    offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    total = int(offsets[-1])
    segs = (np.concatenate(segments).astype(np.int64) if segments
            else np.empty(0, np.int64))
    m, q = space.poses.count, int(s.omega2_samples)
    lo, hi = space.limits[1].velocity
    w2lo, w2hi = np.empty(m), np.empty(m)
    run_pose, tried = np.empty(total, np.int64), np.empty(total, np.int64)
    run_a, run_b = np.empty(total), np.empty(total)
    run_len = np.zeros(len(segments), np.int64)
    grid_w2, grid_w1 = np.empty((total, q)), np.empty((total, q))
    grid_reason = np.empty((total, q), np.int64)
    cand, counts = np.empty((3, 4)), np.zeros(REASONS, np.int64)
    rounds = int(math.ceil(s.boundary_bisections / SECTION_BITS))
    t, area = _search(C, segs, offsets, np.ascontiguousarray(space.poses.phi[:, 0]),
                      float(s.tracking_step_fraction * (hi - lo)), q, rounds, float(tol),
                      int(max_iter), w2lo, w2hi, run_pose, run_a, run_b, run_len, tried,
                      grid_w2, grid_reason, grid_w1, cand, counts)
    runs = tuple((run_pose[o:o + r].copy(), run_a[o:o + r].copy(), run_b[o:o + r].copy())
                 for o, r in zip(offsets[:-1].tolist(), run_len.tolist(), strict=True) if r)
    reason = grid_reason[:t].ravel()
    cells = (np.repeat(tried[:t], q), grid_w2[:t].ravel(), reason == 0, grid_w1[:t].ravel())
    candidates = tuple(Candidate(int(c[0]), float(c[1]), bool(c[2] == 0), float(c[3]))
                       for c in cand if c[2] >= 0)
    return PaperPass(runs, cells, {k: int(v) for k, v in enumerate(counts.tolist()) if v},
                     float(area), candidates)


@njit(cache=True, error_model="numpy")
def _coarse(P, unit, vox, voy, omega_o, mass, sigma, g1, g2, out):
    """The ranges of `coarse_ranges`; a point's launch angle is solved only when it can
    raise the top found so far (v⁺_x > 0 and v⁺_y below v⁺_x tan(top) by `BELOW_SLACK`
    relative: α < top for sure, as `cells_numba`'s range pass): the same top."""
    lo_w, hi_w, top, count = math.inf, -math.inf, -math.inf, 0
    tan_top = -math.inf                        # tan(top) while top < π/2
    for p in range(P.shape[0]):
        for w1 in g1:
            for w2 in g2:
                vx, vy, w, valid = _after(P, unit, vox, voy, omega_o, mass, sigma, p, w1, w2)
                if valid:
                    lo_w, hi_w = min(lo_w, w), max(hi_w, w)
                    count += 1
                    if vx > 0.0 and (top >= 0.5 * math.pi
                                     or vy < vx * tan_top - BELOW_SLACK * (vx + abs(vy))):
                        continue
                    alpha = math.atan2(vy, vx)
                    if alpha > top:
                        top = alpha
                        tan_top = math.tan(top) if top < 0.5 * math.pi else math.inf
    out[0], out[1], out[2], out[3] = lo_w, hi_w, top, count


def coarse_ranges(P, unit, obj, g1, g2) -> tuple[float, float, float, int]:
    """(spin min, spin max, launch angle max, count) of the valid tabulated impacts at every
    pose × g1 (a,) × g2 (b,) [rad/s] (`cells_numba.point_ranges` over that grid, without
    building it; the same numbers: min and max do not depend on the order)."""
    v_o, omega_o, mass, sigma = obj
    out = np.zeros(4)
    _coarse(P, unit, float(v_o[0]), float(v_o[1]), float(omega_o), float(mass), float(sigma),
            np.ascontiguousarray(g1, float), np.ascontiguousarray(g2, float), out)
    return (0.0, 0.0, 0.0, 0) if out[3] == 0 else (float(out[0]), float(out[1]),
                                                    float(out[2]), int(out[3]))
