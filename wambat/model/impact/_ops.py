"""Elementwise operations of the impact kernel, for arrays and for scalars.

`wambat.model.impact.closed_form._kernel` is written once against these names, so the batch path
(NumPy arrays) and the scalar `solve` (float64 scalars, cheaper than 0-d arrays: figures in
docs/impact.md) run the same formulas and give bitwise the same numbers.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["ArrayOps", "ScalarOps"]


class ArrayOps:
    """Elementwise operations of the kernel on NumPy arrays (the batch path)."""

    where = staticmethod(np.where)
    sign = staticmethod(np.sign)
    abs = staticmethod(np.abs)
    sqrt = staticmethod(np.sqrt)
    minimum = staticmethod(np.minimum)
    maximum = staticmethod(np.maximum)


class ScalarOps:
    """The same operations on NumPy float64 scalars (cheaper than on 0-d arrays).

    Both branches of `where` are evaluated, as with np.where; float64 division by
    zero gives inf/nan (under errstate) instead of raising. Results are bitwise
    those of ArrayOps (IEEE arithmetic, correctly rounded sqrt).
    """

    @staticmethod
    def where(cond, x, y):
        return x if cond else y

    @staticmethod
    def sign(x):
        return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0 * x)

    abs = staticmethod(abs)

    @staticmethod
    def sqrt(x):
        return math.sqrt(x) if x >= 0.0 else math.nan

    @staticmethod
    def minimum(x, y):
        return y if y < x else x

    @staticmethod
    def maximum(x, y):
        return y if y > x else x
