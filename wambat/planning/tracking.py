"""Paper mode's incremental tracking of [η_a, η_b] along one segment (Section 6, step 3).

The NumPy reference; `tracking_numba.track_segment` is its compiled twin for the tabulated
sign tests (same arguments, same numbers; the tests compare both). Along the poses of a
segment, the first s_j whose `omega2_samples` values of ω2 over step 1's range admit a
feasible state gives [η_a, η_b] (steps 2-3); each following s_{j+1} re-finds both bounds from
the previous ones: step ω2 outwards while feasible (inwards until feasible), `WINDOW` steps
per call, and refine the last step by `SECTION_BITS`-bit sections (the paper's bisection),
until s_{j+1} is not extendable.
"""

from __future__ import annotations

import numpy as np

from wambat.planning.settings import SECTION_BITS, WINDOW
from wambat.planning.states import StateSpace
from wambat.planning.task_table import TaskTable

__all__ = ["SECTION_BITS", "WINDOW", "track_segment"]



def _refine(space: StateSpace, p: int, inside: np.ndarray, outside: np.ndarray,
            rounds: int, table: TaskTable | None) -> np.ndarray:
    """Move each feasible end `inside` (B,) towards `outside` (B,) as far as still feasible."""
    frac = np.arange(1, 2 ** SECTION_BITS) / 2 ** SECTION_BITS
    for _ in range(rounds):
        pts = inside[:, None] + (outside - inside)[:, None] * frac             # (B, 7)
        ok = space.extend(np.full(pts.size, p), pts.ravel(), table=table,
                          solve=False).found.reshape(pts.shape)
        # the first infeasible point from `inside` ends the feasible stretch
        bad = ~ok
        first_bad = np.where(bad.any(axis=1), np.argmax(bad, axis=1), pts.shape[1])
        k = first_bad - 1
        new_in = np.where(k >= 0, pts[np.arange(len(k)), np.maximum(k, 0)], inside)
        new_out = np.where(first_bad < pts.shape[1],
                           pts[np.arange(len(k)), np.minimum(first_bad, pts.shape[1] - 1)],
                           outside)
        inside, outside = new_in, new_out
    return inside


def _track_bound(space: StateSpace, p: int, start: float, direction: float, step: float,
                 lo: float, hi: float, table: TaskTable | None) -> float | None:
    """The bound of the feasible ω2 at pose p nearest `start`, on the side `direction` (−1 for
    η_a, +1 for η_b): step outwards while feasible, or inwards until feasible, then refine."""
    span = hi - lo
    max_steps = int(np.ceil(span / step)) + 1
    f0 = bool(space.extend(np.array([p]), np.array([start]), table=table,
                           solve=False).found[0])
    sign = direction if f0 else -direction        # outwards if feasible, else inwards
    last, k = start, 0
    while k < max_steps:
        pts = np.clip(start + sign * step * np.arange(k + 1, k + WINDOW + 1), lo, hi)
        ok = space.extend(np.full(WINDOW, p), pts, table=table, solve=False).found
        change = ok != f0
        if change.any():
            i = int(np.argmax(change))
            before = last if i == 0 else float(pts[i - 1])
            feasible, infeasible = (before, float(pts[i])) if f0 else (float(pts[i]), before)
            rounds = int(np.ceil(space.settings.boundary_bisections / SECTION_BITS))
            return float(_refine(space, p, np.array([feasible]), np.array([infeasible]),
                                 rounds, table)[0])
        last, k = float(pts[-1]), k + WINDOW
        if (sign > 0 and last >= hi) or (sign < 0 and last <= lo):
            break
    return last if f0 else None


def _first_interval(space: StateSpace, p: int, lo: float, hi: float,
                    table: TaskTable | None):
    grid = np.linspace(lo, hi, space.settings.omega2_samples)
    ext = space.extend(np.full(grid.size, p), grid, table=table, solve=False)
    return ext, grid[ext.found]


def track_segment(space: StateSpace, seg: np.ndarray, w2lo: np.ndarray, w2hi: np.ndarray,
                  step: float, table: TaskTable | None):
    """(run, cells) along the pose indices `seg`: run = (poses (r,), η_a (r,), η_b (r,)) or
    None; cells = (pose, ω2, found, ω1, reason) (K,) of the first intervals tried (step 2 at
    each s_j before the run starts). w2lo, w2hi (m,) step 1's ranges [rad/s], `step` the
    tracking step [rad/s]."""
    run_p: list[int] = []
    eta_a: list[float] = []
    eta_b: list[float] = []
    tried: list = []
    for p in seg:
        p = int(p)
        if not (w2lo[p] <= w2hi[p]):
            if run_p:
                break
            continue
        if not run_p:                                                     # steps 2-3
            ext, ok = _first_interval(space, p, w2lo[p], w2hi[p], table)
            tried.append((ext.pose, ext.omega2, ext.found, ext.omega1, ext.reason))
            if ok.size:
                run_p, eta_a, eta_b = [p], [float(ok.min())], [float(ok.max())]
            continue
        a = _track_bound(space, p, eta_a[-1], -1.0, step, w2lo[p], w2hi[p], table)
        b = None if a is None else _track_bound(space, p, eta_b[-1], +1.0, step,
                                                w2lo[p], w2hi[p], table)
        if a is None or b is None or a > b:
            break                                    # s_{j+1} is not extendable
        run_p.append(p)
        eta_a.append(a)
        eta_b.append(b)
    run = (np.array(run_p), np.array(eta_a), np.array(eta_b)) if run_p else None
    if not tried:
        return run, (np.empty(0, int), np.empty(0), np.empty(0, bool), np.empty(0),
                     np.empty(0, int))
    return run, tuple(np.concatenate(x) for x in zip(*tried, strict=True))
