"""Swing QPs sized to the remaining swing: one `SwingQP` per horizon bucket.

A `SwingQP` has M = ⌈max_horizon / Δ⌉ intervals (300 for 0.6 s at 2 ms); a swing of n < M
intervals pins the first M − n knots to the lead-in, and OSQP still iterates over them: in
a re-plan with 0.4 → 0.2 s left, 1/3 to 2/3 of each iteration was spent on pinned knots.
`SwingQPBuckets` keeps one `SwingQP` per bucket of `bucket_knots` intervals (25, 50, ...,
M), all set up once in the constructor, and a cycle uses the smallest bucket whose M_b ≥ n.
The knots are counted back from t* in every bucket (knot i of a bucket of M_b intervals sits
at t* − (M_b − i) Δ), so the same knot times, and the same primal/dual values, sit at the
tail of every layout: when a cycle changes bucket the new one is warm-started with the
previous bucket's last iterate, duals and ρ, moved by M_old − M_new knots (`take_over`;
rows or variables without a counterpart, in front of the old layout, start at 0).
"""

from __future__ import annotations

import bisect
import dataclasses
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from wambat.trajectory.mpc.qp import SwingQP, SwingQPSettings, knot_grid
from wambat.validate import positive_int

if TYPE_CHECKING:
    from wambat.config import JointLimits

__all__ = ["DEFAULT_BUCKET_KNOTS", "SwingQPBuckets", "bucket_sizes", "tail_map",
           "take_over"]

# Intervals per bucket (50 ms at 2 ms knots): a re-plan every camera frame (≈ 3.5 knots)
# changes bucket every ≈ 7 frames; the QP carries at most 24 pinned knots.
DEFAULT_BUCKET_KNOTS = 25


def bucket_sizes(intervals: int, bucket_knots: int) -> tuple[int, ...]:
    """(M_b, ...) ascending: multiples of bucket_knots below `intervals`, then `intervals`."""
    bucket_knots = positive_int("bucket_knots", bucket_knots)
    return tuple(range(bucket_knots, intervals, bucket_knots)) + (intervals,)


def tail_map(src: SwingQP, dst: SwingQP
             ) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray]]:
    """(variables (dst.n_var,), rows (dst.n_con,), fold): for each variable and row of `dst`
    the index of the one of `src` at the same knot time (knots counted back from t*), −1
    where `src` has none (dst longer). fold = (dst rows, src rows): when dst is shorter, its
    first knot's box rows and the src dynamics rows into that knot, which dst does not have:
    their duals go to those box rows (`take_over`), so the moved duals keep
    stationarity at that knot."""
    assert src.k == dst.k and src.with_torque == dst.with_torque
    k, d = dst.k, src.m - dst.m
    j: np.ndarray       # index grids of changing dimension
    i: np.ndarray
    c: np.ndarray
    j, i, c = np.meshgrid(np.arange(k), np.arange(dst.m + 1), np.arange(3), indexing="ij")
    states = np.where(i + d >= 0, src.state_index(j, i + d, c), -1).reshape(-1)
    j, i = np.meshgrid(np.arange(k), np.arange(dst.m), indexing="ij")
    jerks = np.where(i + d >= 0, src.jerk_index(j, i + d), -1).reshape(-1)
    variables = np.concatenate([states, jerks])      # dst's variable order
    j, i, c = np.meshgrid(np.arange(k), np.arange(dst.m), np.arange(3), indexing="ij")
    dyn = np.where(i + d >= 0, ((j * src.m + i + d) * 3 + c), -1).reshape(-1)
    box = np.where(variables >= 0, src.rows_box.start + variables, -1)
    parts = [dyn, box]
    if dst.with_torque:
        i, q = np.meshgrid(np.arange(dst.m + 1), np.arange(2), indexing="ij")
        parts.append(np.where(i + d >= 0, src.rows_torque.start + 2 * (i + d) + q,
                              -1).reshape(-1))
    fold = (np.zeros(0, dtype=int), np.zeros(0, dtype=int))
    if d > 0:
        j, c = np.meshgrid(np.arange(k), np.arange(3), indexing="ij")
        fold = ((dst.rows_box.start + dst.state_index(j, 0, c)).reshape(-1),
                ((j * src.m + d - 1) * 3 + c).reshape(-1))
    return variables, np.concatenate(parts), fold


def take_over(qp: SwingQP, other: SwingQP, variables: np.ndarray, rows: np.ndarray,
              fold: tuple[np.ndarray, np.ndarray] | None = None) -> None:
    """qp continues from `other`'s last OSQP iterate, solved duals and ρ (OSQP gets the
    iterate and ρ when it iterates from them: `SwingQP.solve`): variable i and row
    r of qp take `other`'s variables[i] and rows[r] (−1: 0), the same knot of another
    horizon (`tail_map`); fold = (rows of qp, rows of other): the duals of those rows of
    `other` are added to these rows (same variable, another row: stationarity
    P z + Aᵀ y = 0 is kept)."""
    def moved(values: np.ndarray, index: np.ndarray) -> np.ndarray:
        return np.where(index >= 0, values[np.maximum(index, 0)], 0.0)

    def moved_duals(y: np.ndarray) -> np.ndarray:
        out = moved(y, rows)
        if fold is not None and fold[0].size:
            mine, theirs = fold
            out[mine] += y[theirs] * other._row_scale[theirs] / qp._row_scale[mine]
        return out

    x, y = other._last_iterate      # of its last solved cycle (a failed one diverges)
    x, y = moved(x, variables), moved_duals(y)
    qp._y_solved = moved_duals(other._y_solved)
    # ADMM's step size as OSQP adapted it and the moved iterate: given to OSQP when it
    # iterates from them (`SwingQP.solve`), not for a start at the exact optimum, where
    # neither matters (setting ρ refactorizes: ≈ 1-2 ms at 200 knots)
    qp._last_iterate, qp._solved_rho = (x, y), other._solved_rho
    qp._rho_pending, qp._iterate_pending = other._solved_rho, True


class SwingQPBuckets:
    """`SwingQP`s for K joints over the horizons `bucket_sizes(M, bucket_knots)` Δ.

    `select(tau)` returns the bucket for a swing of τ (the smallest holding its n intervals;
    τ beyond max_horizon: the largest, whose `solve` raises), warm-started from the bucket
    used before when it changes. Sizes and knot times are per bucket: `current` (the last
    cycle's), `full` (the whole horizon) or `bucket_for(tau)`; `spacing` is shared.
    """

    def __init__(self, limits: Sequence[JointLimits], settings: SwingQPSettings | None = None,
                 with_torque: bool = False, bucket_knots: int = DEFAULT_BUCKET_KNOTS):
        self.settings = settings or SwingQPSettings()
        sizes = bucket_sizes(self.settings.intervals, bucket_knots)
        spacing = self.settings.knot_spacing
        self.buckets = tuple(
            SwingQP(limits, dataclasses.replace(self.settings, max_horizon=size * spacing),
                    with_torque=with_torque) for size in sizes)
        assert tuple(qp.m for qp in self.buckets) == sizes
        self.sizes = np.array(sizes)
        self._size_list = tuple(int(m) for m in sizes)
        self.with_torque = with_torque
        # the knot-time maps between layouts, for the usual change (one bucket down, as
        # the swing shortens) prepared here, others on first use
        self._maps: dict[tuple[int, int], tuple] = {
            (big.m, small.m): tail_map(big, small)
            for small, big in zip(self.buckets[:-1], self.buckets[1:], strict=True)}
        self.current = self.buckets[-1]

    @property
    def full(self) -> SwingQP:
        """The bucket of the whole horizon (M intervals)."""
        return self.buckets[-1]

    @property
    def spacing(self) -> float:
        """The knot spacing Δ [s], the same in every bucket."""
        return self.full.spacing

    def bucket_for(self, tau: float) -> SwingQP:
        """The smallest bucket holding the n intervals of a swing of τ [s]."""
        n, _ = knot_grid(tau, self.spacing)
        b = min(bisect.bisect_left(self._size_list, n), len(self.buckets) - 1)  # searchsorted
        return self.buckets[b]

    def select(self, tau: float) -> SwingQP:
        """The bucket for τ, made current; on a change of bucket it takes over the previous
        one's OSQP iterate and duals (moved to its layout), so its solve is warm."""
        qp = self.bucket_for(tau)
        old = self.current
        if qp is not old:
            key = (old.m, qp.m)
            if key not in self._maps:
                self._maps[key] = tail_map(old, qp)
            take_over(qp, old, *self._maps[key])
            self.current = qp
        return qp

    def set_time_limit(self, seconds: float) -> None:
        """OSQP's time budget per solve in every bucket (`SwingQP.set_time_limit`)."""
        for qp in self.buckets:
            qp.set_time_limit(seconds)

    def reset(self) -> None:
        """Every bucket starts cold (`SwingQP.reset`)."""
        for qp in self.buckets:
            qp.reset()
