"""Region mode's distance of each feasible cell from Ξ's boundary, compiled (numba, cache=True).

`boundary_distance(found, d0, d1)` is the exact Euclidean distance transform of the grid
`found` (r, q) padded by one infeasible cell on every side, with the cell spacings d0, d1
along its axes: for each feasible cell the distance to the nearest infeasible (or padding)
cell, sqrt((Δi d0)² + (Δj d1)²). The nearest infeasible cell b of a feasible cell f is always
4-adjacent to a feasible cell (stepping from b one cell towards f along an axis where they
differ brings it strictly closer, so that cell is feasible), so only those boundary cells are
candidates: O(feasible × boundary) instead of a pass over the whole grid. The reference is
scipy's `distance_transform_edt` (`search.choose_innermost` without numba; the tests compare
both).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["boundary_distance"]


@njit(cache=True)
def _distance(F, d0, d1, out):
    r, q = F.shape
    bi = np.empty((r + 2) * (q + 2), np.int64)
    bj = np.empty((r + 2) * (q + 2), np.int64)
    nb = 0
    for i in range(-1, r + 1):                       # infeasible cells next to a feasible one
        for j in range(-1, q + 1):
            inside = 0 <= i < r and 0 <= j < q
            if inside and F[i, j]:
                continue
            near = False
            for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                a, b = i + di, j + dj
                if 0 <= a < r and 0 <= b < q and F[a, b]:
                    near = True
            if near:
                bi[nb], bj[nb] = i, j
                nb += 1
    for i in range(r):
        for j in range(q):
            if not F[i, j]:
                out[i, j] = 0.0
                continue
            best = math.inf
            for k in range(nb):
                x, y = (bi[k] - i) * d0, (bj[k] - j) * d1
                s = x * x + y * y
                if s < best:
                    best = s
            out[i, j] = math.sqrt(best)


def boundary_distance(found: np.ndarray, d0: float, d1: float) -> np.ndarray:
    """(r, q) distance of each feasible cell of `found` (r, q) from the nearest infeasible
    cell or the grid's edge, with spacings d0, d1 (0 on infeasible cells)."""
    F = np.ascontiguousarray(found, np.bool_)
    out = np.zeros(F.shape)
    _distance(F, float(d0), float(d1), out)
    return out
