"""Vectorized unions of closed intervals: the reachable sets of terminal velocities or angles.

An `IntervalUnion` holds, for every element of a batch of shape S, up to m disjoint closed
intervals [lo, hi], sorted by lo and NaN-padded at the end: arrays `lo`, `hi` of shape
S + (m,). The planner's steps 1 and 2(a) of Section 6 reduce the range of a joint velocity
to such a set (for the quartic it is always one interval per element; other generators may
return several).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

__all__ = ["IntervalUnion"]


def _normalize(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sort, drop empty (lo > hi or NaN) intervals, merge overlapping ones, pad with NaN.

    lo, hi: (..., m). Returns arrays of the same shape.
    """
    lo = np.array(lo, dtype=float)
    hi = np.array(hi, dtype=float)
    valid = np.isfinite(lo) | np.isfinite(hi)
    valid &= ~(np.isnan(lo) | np.isnan(hi)) & (lo <= hi)
    lo = np.where(valid, lo, np.inf)
    hi = np.where(valid, hi, np.inf)
    order = np.argsort(lo, axis=-1, kind="stable")
    lo = np.take_along_axis(lo, order, axis=-1)
    hi = np.take_along_axis(hi, order, axis=-1)
    valid = np.take_along_axis(valid, order, axis=-1)
    if lo.shape[-1] == 0:
        return lo, hi
    # running maximum of the upper ends of the intervals before each one
    reach = np.maximum.accumulate(np.where(valid, hi, -np.inf), axis=-1)
    prev = np.concatenate([np.full(lo.shape[:-1] + (1,), -np.inf), reach[..., :-1]], axis=-1)
    starts = valid & (lo > prev)  # an interval that does not touch the ones before it
    group = np.cumsum(starts, axis=-1) - 1  # index of the merged interval each one joins
    m = lo.shape[-1]
    out_lo = np.full(lo.shape, np.nan)
    out_hi = np.full(lo.shape, np.nan)
    idx = np.where(valid, group, m)  # invalid ones go to a scratch slot
    flat = lo.reshape(-1, m)
    n = flat.shape[0]
    rows = np.repeat(np.arange(n), m)
    col = idx.reshape(-1)
    scratch_lo = np.full((n, m + 1), np.inf)
    scratch_hi = np.full((n, m + 1), -np.inf)
    np.minimum.at(scratch_lo, (rows, col), flat.reshape(-1))
    np.maximum.at(scratch_hi, (rows, col), hi.reshape(-1))
    used = np.isfinite(scratch_lo[:, :m]) | np.isfinite(scratch_hi[:, :m])
    used &= scratch_lo[:, :m] <= scratch_hi[:, :m]
    out_lo = np.where(used, scratch_lo[:, :m], np.nan).reshape(lo.shape)
    out_hi = np.where(used, scratch_hi[:, :m], np.nan).reshape(lo.shape)
    return out_lo, out_hi


@dataclass(frozen=True)
class IntervalUnion:
    """For each batch element, a union of disjoint closed intervals.

    lo, hi: (..., m) lower and upper ends, sorted by lo, NaN-padded (a NaN pair is no interval).
    Build with `IntervalUnion.from_bounds` (one interval each, empty where lo > hi) or
    `IntervalUnion.from_arrays` (any intervals; sorted and merged).
    """

    lo: np.ndarray
    hi: np.ndarray

    def __post_init__(self) -> None:
        lo = np.asarray(self.lo, dtype=float)
        hi = np.asarray(self.hi, dtype=float)
        if lo.shape != hi.shape or lo.ndim == 0:
            raise ValueError(f"IntervalUnion needs lo, hi of equal shape (..., m), got "
                             f"{lo.shape} and {hi.shape}")
        lo.setflags(write=False)
        hi.setflags(write=False)
        object.__setattr__(self, "lo", lo)
        object.__setattr__(self, "hi", hi)

    @classmethod
    def from_bounds(cls, lo: np.ndarray, hi: np.ndarray) -> IntervalUnion:
        """One interval [lo, hi] per element (shape S each); empty where lo > hi or NaN."""
        lo = np.asarray(lo, dtype=float)
        hi = np.asarray(hi, dtype=float)
        lo, hi = np.broadcast_arrays(lo, hi)
        ok = lo <= hi
        return cls(np.where(ok, lo, np.nan)[..., None], np.where(ok, hi, np.nan)[..., None])

    @classmethod
    def from_arrays(cls, lo: np.ndarray, hi: np.ndarray) -> IntervalUnion:
        """Intervals given as (..., m) arrays in any order, possibly overlapping or empty."""
        return cls(*_normalize(lo, hi))

    @classmethod
    def empty(cls, shape: tuple[int, ...] = ()) -> IntervalUnion:
        """The empty set for every element of a batch of shape `shape`."""
        return cls(np.full(shape + (1,), np.nan), np.full(shape + (1,), np.nan))

    @property
    def shape(self) -> tuple[int, ...]:
        """The batch shape S."""
        return self.lo.shape[:-1]

    def is_empty(self) -> np.ndarray:
        """(S) True where the union holds no point."""
        return ~np.any(self.lo <= self.hi, axis=-1)

    def contains(self, x: np.ndarray) -> np.ndarray:
        """Whether x (broadcast against S) lies in the union; returns a bool array."""
        x = np.asarray(x, dtype=float)[..., None]
        return np.any((self.lo <= x) & (x <= self.hi), axis=-1)

    def measure(self) -> np.ndarray:
        """(S) total length of the intervals."""
        return np.nansum(np.where(self.lo <= self.hi, self.hi - self.lo, 0.0), axis=-1)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(S) smallest and largest point of each union; NaN where empty."""
        with np.errstate(all="ignore"):
            lo = np.where(self.is_empty(), np.nan, np.nanmin(
                np.where(np.isnan(self.lo), np.inf, self.lo), axis=-1))
            hi = np.where(self.is_empty(), np.nan, np.nanmax(
                np.where(np.isnan(self.hi), -np.inf, self.hi), axis=-1))
        return lo, hi

    def intersect(self, other: IntervalUnion | tuple[float, float]) -> IntervalUnion:
        """Elementwise intersection with another union (batch shapes broadcast) or a pair."""
        if not isinstance(other, IntervalUnion):
            a, b = other
            other = IntervalUnion(np.array([float(a)]), np.array([float(b)]))
        lo = np.maximum(self.lo[..., :, None], other.lo[..., None, :])
        hi = np.minimum(self.hi[..., :, None], other.hi[..., None, :])
        shape = lo.shape[:-2] + (lo.shape[-2] * lo.shape[-1],)
        return IntervalUnion.from_arrays(lo.reshape(shape), hi.reshape(shape))

    def to_list(self) -> list:
        """Nested Python lists: per element a list of (lo, hi) pairs (a bare list if S = ())."""
        def one(lo_row: np.ndarray, hi_row: np.ndarray) -> list[tuple[float, float]]:
            return [(float(a), float(b)) for a, b in zip(lo_row, hi_row, strict=True) if a <= b]

        if self.lo.ndim == 1:
            return one(self.lo, self.hi)
        return [IntervalUnion(self.lo[i], self.hi[i]).to_list() for i in range(self.lo.shape[0])]

    def __iter__(self) -> Iterator:
        """Over the first batch axis (sub-unions), or over the (lo, hi) pairs if S = ()."""
        if self.lo.ndim == 1:
            return iter(self.to_list())
        return (IntervalUnion(self.lo[i], self.hi[i]) for i in range(self.lo.shape[0]))

    def __getitem__(self, index) -> IntervalUnion:
        """The sub-union of batch element(s) `index` (indexes the batch axes only)."""
        if self.lo.ndim == 1:
            raise IndexError("an IntervalUnion of batch shape () has no elements to index")
        return IntervalUnion(self.lo[index], self.hi[index])

    def __len__(self) -> int:
        return len(self.to_list()) if self.lo.ndim == 1 else self.lo.shape[0]
