"""The two searches of the feasible region Ξ in the (φ1, ω2) plane at one t* (Section 6).

- `paper_search`: Section 6 as written (its sign tests of (53) from one coarse `TaskTable`
  per t* when `task_table` is set, the chosen state solved with the predictor). Along each
  segment of feasible poses, the first s_j
  whose discretized ω2 values (step 2, over step 1's reduced range) admit a feasible state
  gives [η_a, η_b]; each following s_{j+1} re-finds both bounds by stepping ω2 from the
  previous bound (outwards while feasible, inwards until feasible) and refining the last step
  (the paper's bisection; here `boundary_bisections` halvings done as 3-bit sections, seven
  points per call), until s_{j+1} is not extendable. The state is the choice (65): the median
  sample i of the run and the middle of [η_{i,a}, η_{i,b}].
- `region_search`: the whole region at `contact_samples` × `omega2_samples` cells (ω1 by
  bisection on (53) in each), batched in one call; its choice rule (`region_choice`) is
  `choose_innermost`, or `robust.choose_robust` (the inner cell whose crossing moves least
  under the planner's uncertainty).

Both return a `Region` (the cells or tracked intervals found, the area, the choice).
Deviation from the paper: it speaks of one segment; here every segment is searched and the
run with the most samples is used (`docs/planner.md`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wambat.planning import tracking
from wambat.planning.kernels import kernel
from wambat.planning.robust import choose_robust
from wambat.planning.states import MAX_BISECTIONS, TABLE_TOLERANCE, StateSpace

__all__ = ["Choice", "Region", "TrackedRun", "boundary_margins", "paper_search", "region_search"]

MAX_CHOICE_TRIES = 5   # region mode: innermost cells tried when one's ω1 does not solve


@dataclass(frozen=True)
class Choice:
    """The chosen cell: pose index, ω1, ω2 [rad/s]."""

    pose: int
    omega1: float
    omega2: float


@dataclass(frozen=True)
class TrackedRun:
    """A run of consecutive poses of one segment with their [η_a, η_b] (paper mode)."""

    poses: np.ndarray   # (r,) pose indices
    eta_a: np.ndarray   # (r,) [rad/s]
    eta_b: np.ndarray   # (r,)


@dataclass(frozen=True)
class Region:
    """Ξ as found by one search."""

    mode: str
    cells_pose: np.ndarray      # (K,) pose index of each evaluated cell
    cells_omega2: np.ndarray    # (K,)
    cells_found: np.ndarray     # (K,) bool
    cells_omega1: np.ndarray    # (K,)
    runs: tuple[TrackedRun, ...]
    area: float                 # [rad²/s] in the (φ1, ω2) plane
    choice: Choice | None
    reason_counts: dict[int, int]   # `Extension.reason` code -> cells


def _phi1_spacing(space: StateSpace, poses: np.ndarray) -> np.ndarray:
    """Width of φ1 each pose of a run stands for (half the gaps to its neighbours) [rad]."""
    phi1 = space.poses.phi[poses, 0]
    if phi1.size < 2:
        return np.zeros(phi1.size)
    gaps = np.abs(np.diff(phi1))
    return 0.5 * (np.concatenate([gaps[:1], gaps]) + np.concatenate([gaps, gaps[-1:]]))


def paper_search(space: StateSpace, compiled: bool = True) -> Region:
    """Section 6, steps 1-3 with the incremental tracking and the choice (65).

    With the task and impulse tables (the defaults) and numba, one compiled call per t*
    (`paper_numba.paper_pass`: every segment, both bounds, the first intervals and (65)'s
    candidates); compiled=False or without them: the NumPy reference, segment by segment
    (`tracking.track_segment`) and (65) through `StateSpace.extend(..., compiled=False)`.
    Both then solve the chosen ω1 again with the predictor (`StateSpace.refine`)."""
    s = space.settings
    table = space.coarse_table() if s.task_table else None
    impl = kernel("paper_numba") if compiled and table is not None and s.impulse_table else None
    if impl is not None:
        found = impl.paper_pass(space, table, TABLE_TOLERANCE, MAX_BISECTIONS)
        choice = None
        for c in found.candidates:    # (65)'s middle, then the bounds (footnote 11)
            w1 = space.refine(c.pose, c.omega2, c.omega1) if c.found else math.nan
            if math.isfinite(w1):
                choice = Choice(c.pose, w1, c.omega2)
                break
        pose, w2, ok, w1 = found.cells
        return Region("paper", pose, w2, ok, w1, tuple(TrackedRun(*r) for r in found.runs),
                      found.area, choice, found.reason_counts)
    return _paper_reference(space, table)


def _paper_reference(space: StateSpace, table) -> Region:
    """`paper_search` segment by segment in NumPy (`tracking.track_segment`)."""
    s = space.settings
    w2lo, w2hi = space.omega2_range()                                         # step 1
    lo_all, hi_all = space.limits[1].velocity
    step = s.tracking_step_fraction * (hi_all - lo_all)
    runs: list[TrackedRun] = []
    cells: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []
    reasons: dict[int, int] = {}
    for seg in space.poses.segments:
        run, tried = tracking.track_segment(space, seg, w2lo, w2hi, step, table)
        cells.append(tried[:4])        # the first intervals tried (step 2 at each s_j)
        for r, c in zip(*np.unique(tried[4], return_counts=True), strict=True):
            reasons[int(r)] = reasons.get(int(r), 0) + int(c)
        if run is not None:
            runs.append(TrackedRun(*run))
    area = sum(float(np.sum(_phi1_spacing(space, r.poses) * (r.eta_b - r.eta_a))) for r in runs)
    choice = None
    if runs:
        best = max(runs, key=lambda r: r.poses.size)
        i = best.poses.size // 2                          # i = j + ⌊l/2⌋
        p = int(best.poses[i])
        # eq. (65); footnote 11 assumes the middle is feasible: if not, the nearer bound is
        for w2 in (0.5 * (best.eta_a[i] + best.eta_b[i]), best.eta_a[i], best.eta_b[i]):
            ext = space.extend(np.array([p]), np.array([w2]), table=table, compiled=False)
            w1 = float(ext.omega1[0])
            if ext.found[0] and table is not None:   # solved again with the predictor
                w1 = space.refine(p, float(w2), w1)
            if np.isfinite(w1):
                choice = Choice(p, w1, float(w2))
                break
    cat = [np.concatenate(x) if cells else np.empty(0) for x in zip(*cells, strict=True)] \
        if cells else [np.empty(0, int), np.empty(0), np.empty(0, bool), np.empty(0)]
    return Region("paper", cat[0].astype(int), cat[1], cat[2].astype(bool), cat[3], tuple(runs),
                  area, choice, reasons)


def region_search(space: StateSpace) -> Region:
    """The whole region: every pose × `omega2_samples` values of ω2 over Ω2, one batch."""
    s = space.settings
    m = space.poses.count
    lo, hi = space.limits[1].velocity
    grid = np.linspace(lo, hi, s.omega2_samples)
    pose = np.repeat(np.arange(m), grid.size)
    ext, table = space.extend(pose, np.tile(grid, m), tabulate=s.task_table, solve=False,
                              return_table=True)
    found = ext.found.reshape(m, grid.size)
    dw2 = grid[1] - grid[0]
    area = 0.0
    best_seg, best_area = None, 0.0
    for seg in space.poses.segments:
        a = float(np.sum(_phi1_spacing(space, seg) * found[seg].sum(axis=1) * dw2))
        area += a
        if a > best_area:
            best_seg, best_area = seg, a
    choice = None
    if best_seg is not None:
        phi1 = space.poses.phi[best_seg, 0]
        ranked = None
        if s.region_choice == "robust":      # robust.py: the least moved among the inner
            ranked = choose_robust(space, best_seg, grid, found[best_seg],
                                   ext.omega1.reshape(m, grid.size)[best_seg],
                                   boundary_margins(phi1, grid, found[best_seg]),
                                   limit=MAX_CHOICE_TRIES)
        if ranked is None:                   # innermost, or robust without its kernels
            ranked = choose_innermost(phi1, grid, found[best_seg], limit=MAX_CHOICE_TRIES)
        for j, k in ranked:      # the next best when ω1 does not solve
            p = int(best_seg[j])
            one = space.extend(np.array([p]), grid[k:k + 1], table=table)   # step 2(b)iii
            w1 = float(one.omega1[0])
            if table is not None and np.isfinite(w1):   # solved again with the predictor
                w1 = space.refine(p, float(grid[k]), w1)
            if np.isfinite(w1):
                choice = Choice(p, w1, float(grid[k]))
                break
    reasons = {int(r): int(c) for r, c in zip(*np.unique(ext.reason, return_counts=True),
                                              strict=True)}
    return Region("region", ext.pose, ext.omega2, ext.found, ext.omega1, (), area, choice,
                  reasons)


def choose_innermost(phi1: np.ndarray, omega2: np.ndarray, found: np.ndarray,
                     limit: int | None = None, compiled: bool = True) -> list[tuple[int, int]]:
    """The feasible cells ranked by their distance from Ξ's boundary (a non-feasible cell or
    the grid's edge), farthest first, with φ1 and ω2 each scaled by the region's own extent,
    so that neither axis dominates.

    phi1 (r,), omega2 (q,), found (r, q) → [(row, column), …] (the first `limit` only when
    given). Ties go to the cell nearest the feasible cells' centroid. The distances by the
    compiled `choice_numba.boundary_distance` when numba is installed (compiled=False:
    scipy's exact distance transform, the reference)."""
    rows, cols = np.nonzero(found)
    dist = boundary_margins(phi1, omega2, found, compiled)
    centre = np.array([rows.mean(), cols.mean()])
    score = dist[rows, cols] - 1e-9 * np.hypot(rows - centre[0], cols - centre[1])
    order = np.argsort(-score, kind="stable")[:limit]
    return [(int(rows[i]), int(cols[i])) for i in order]


def boundary_margins(phi1: np.ndarray, omega2: np.ndarray, found: np.ndarray,
                     compiled: bool = True) -> np.ndarray:
    """(r, q) each feasible cell's distance from Ξ's boundary (`choose_innermost`'s metric:
    φ1 and ω2 each scaled by the feasible cells' extent; 0 on infeasible cells)."""
    rows, cols = np.nonzero(found)
    if not rows.size:
        return np.zeros(found.shape)
    ext1 = max(float(np.ptp(phi1[rows])), 1e-12)
    ext2 = max(float(np.ptp(omega2[cols])), 1e-12)
    d1 = max(float(np.mean(np.abs(np.diff(phi1)))) if phi1.size > 1 else ext1, 1e-12)
    d2 = float(omega2[1] - omega2[0]) if omega2.size > 1 else ext2
    return _boundary_distance(found, d1 / ext1, d2 / ext2, compiled)


def _boundary_distance(found: np.ndarray, s1: float, s2: float, compiled: bool) -> np.ndarray:
    """Distance (r, q) of each feasible cell from the nearest infeasible one or the edge."""
    if compiled:
        try:
            from wambat.planning import choice_numba
        except ImportError:  # pragma: no cover - numba is a dependency
            pass
        else:
            return choice_numba.boundary_distance(found, s1, s2)
    from scipy.ndimage import distance_transform_edt

    padded = np.pad(found, 1, constant_values=False)
    return distance_transform_edt(padded, sampling=(s1, s2))[1:-1, 1:-1]
