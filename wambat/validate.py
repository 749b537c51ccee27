"""Shared validators for user input, so that error messages stay uniform.

Each function checks one rule and raises `InputError` naming the parameter, its
value and the rule; it returns the (converted) value when the rule holds.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

from wambat.errors import InputError

__all__ = [
    "MAX_BATCH",
    "array_within",
    "batch_size",
    "choice",
    "finite",
    "finite_array",
    "in_closed",
    "integer",
    "interval",
    "limit_range",
    "non_negative",
    "positive",
    "positive_int",
    "real_array",
    "spd",
    "time_axis",
    "unit_vector",
]


# NumPy dtype kinds that are not numbers though float() reads them: str, bytes, bool
_NOT_NUMBERS = "USb"
# complex: float() would drop the imaginary part (with a ComplexWarning only)
_COMPLEX = "c"
_FLOAT64 = np.dtype(np.float64)
# entries up to which a float64 array is checked as Python floats (cheaper than NumPy's
# reductions for the few values of a real-time cycle's start, terminal, jerk)
_SMALL = 16
# largest batch (elements) a batched call accepts, so that a mistaken broadcast fails at once
# instead of exhausting memory in the batched closed forms; larger batches are split by the
# caller
MAX_BATCH = 10_000_000


def _fmt(value: object) -> str:
    arr = np.asarray(value)
    if arr.ndim == 0:
        return repr(arr.item())
    return np.array2string(arr, precision=6, threshold=12)


def finite(name: str, value: object) -> float:
    """Return `value` as a float; it must be a finite real number (not a string or a bool,
    which `float` would read as one: "0.4", True; not complex, whose imaginary part it would
    drop)."""
    if isinstance(value, (str, bytes, bool, np.bool_)) or (
            isinstance(value, np.ndarray) and value.dtype.kind in _NOT_NUMBERS):
        raise InputError(f"{name} = {value!r} must be a number")
    if isinstance(value, (complex, np.complexfloating)) or (
            isinstance(value, np.ndarray) and value.dtype.kind in _COMPLEX):
        raise InputError(f"{name} = {value!r} must be a real number, not complex")
    try:
        x = float(value)  # type: ignore[arg-type]   # anything else raises, caught here
    except (TypeError, ValueError) as err:
        raise InputError(f"{name} = {value!r} must be a number") from err
    if not math.isfinite(x):
        raise InputError(f"{name} = {x!r} must be finite")
    return x


def finite_array(name: str, value: object,
                 shape: tuple[int | None, ...] | None = None, exact: bool = False) -> np.ndarray:
    """Return `value` as a float array; every entry finite, trailing shape `shape`.

    `None` in `shape` matches any length. The shape is checked on the trailing axes, or on
    all axes with `exact` (no leading batch axes allowed). Strings, bools and complex
    numbers raise (no silent casts).
    """
    if (type(value) is np.ndarray and value.dtype == _FLOAT64 and value.size <= _SMALL
            and shape is not None and value.shape == shape
            and all(map(math.isfinite, value.ravel().tolist()))):
        return value           # a real-time cycle's few values: no conversions
    arr = real_array(name, value, shape, exact)
    # a sum is finite exactly when every entry is, unless finite entries overflow it (then
    # the entries are tested one by one): one reduction instead of a mask and a reduction
    if arr.size and not math.isfinite(float(np.sum(arr))) and not np.all(np.isfinite(arr)):
        raise InputError(f"{name} = {_fmt(arr)} must be finite")
    return arr


def real_array(name: str, value: object,
               shape: tuple[int | None, ...] | None = None, exact: bool = False) -> np.ndarray:
    """Return `value` as a float array of real numbers (NaN and inf allowed: for batched
    calls that mark such rows invalid) of trailing shape `shape` (as `finite_array`).

    Strings, bools and complex numbers raise (no silent casts)."""
    raw = value if isinstance(value, np.ndarray) else np.asarray(value)
    if raw.dtype.kind in _NOT_NUMBERS:      # strings or bools, which float() would read
        raise InputError(f"{name} = {value!r} must be an array of numbers")
    if raw.dtype.kind in _COMPLEX:
        raise InputError(f"{name} = {_fmt(raw)} must be real, not complex")
    try:
        arr = np.asarray(raw, dtype=float)
    except (TypeError, ValueError) as err:
        raise InputError(f"{name} = {value!r} must be an array of numbers") from err
    if shape is not None:
        fits = arr.ndim == len(shape) if exact else arr.ndim >= len(shape)
        tail = arr.shape[arr.ndim - len(shape):] if fits else None
        if tail is None or any(s is not None and s != t for s, t in zip(shape, tail, strict=True)):
            want = "(" + ", ".join("n" if s is None else str(s) for s in shape) + ")"
            kind = "shape" if exact else "trailing shape"
            raise InputError(f"{name} has shape {arr.shape}, expected {kind} {want}")
    return arr


def positive(name: str, value: float) -> float:
    """Return `value`; it must be finite and > 0."""
    x = finite(name, value)
    if x <= 0.0:
        raise InputError(f"{name} = {x!r} must be > 0")
    return x


def integer(name: str, value: object, minimum: int = 1) -> int:
    """Return `value` as an int; it must be a whole number >= minimum (25, 3.0; not 2.5,
    NaN, inf, None, "25" or True)."""
    if (not isinstance(value, (int, float, np.integer, np.floating))
            or isinstance(value, (bool, np.bool_)) or not math.isfinite(value)
            or value != int(value) or value < minimum):
        raise InputError(f"{name} = {value!r} must be an integer >= {minimum}")
    return int(value)


def positive_int(name: str, value: object) -> int:
    """Return `value` as an int; it must be a whole number >= 1 (`integer`)."""
    return integer(name, value, 1)


def choice(name: str, value: object, options: Iterable[str]) -> str:
    """Return `value`; it must be one of `options` (the error lists them)."""
    valid = tuple(options)
    if not isinstance(value, str) or value not in valid:
        raise InputError(f"{name} = {value!r} is unknown; valid: {', '.join(valid)}")
    return value


def batch_size(name: str, size: int, limit: int = MAX_BATCH) -> int:
    """Return `size`; a batch of `size` elements must not exceed `limit` (memory)."""
    if size > limit:
        raise InputError(f"{name} has {size} elements, more than the limit of {limit} of one "
                         "call; split the batch")
    return size


def non_negative(name: str, value: float) -> float:
    """Return `value`; it must be finite and >= 0."""
    x = finite(name, value)
    if x < 0.0:
        raise InputError(f"{name} = {x!r} must be >= 0")
    return x


def in_closed(name: str, value: float, lo: float, hi: float) -> float:
    """Return `value`; it must be finite and lie in [lo, hi]."""
    x = finite(name, value)
    if not lo <= x <= hi:
        raise InputError(f"{name} = {x!r} must lie in [{lo}, {hi}]")
    return x


def _pair(name: str, value: object) -> tuple[float, float]:
    """`value` as two real numbers (not strings, bools or complex), else InputError."""
    try:
        items = list(value)  # type: ignore[call-overload]   # not iterable: raises
    except TypeError as err:
        raise InputError(f"{name} = {value!r} must be a pair [min, max]") from err
    if len(items) != 2:
        raise InputError(f"{name} = {value!r} must be a pair [min, max]")
    if any(isinstance(v, (str, bytes, bool, np.bool_, complex, np.complexfloating))
           for v in items):
        raise InputError(f"{name} = {value!r} must be a pair of real numbers")
    try:
        lo, hi = (float(v) for v in items)
    except (TypeError, ValueError) as err:
        raise InputError(f"{name} = {value!r} must be a pair [min, max]") from err
    return lo, hi


def interval(name: str, value: object) -> tuple[float, float]:
    """Return `value` as (lo, hi); two finite numbers with lo < hi."""
    lo, hi = _pair(name, value)
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise InputError(f"{name} = [{lo}, {hi}] must be finite")
    if not lo < hi:
        raise InputError(f"{name} = [{lo}, {hi}] must have min < max")
    return lo, hi


def limit_range(name: str, value: object) -> tuple[float, float]:
    """Return `value` as (lo, hi) with lo < hi; an end may be infinite (no limit), not NaN."""
    lo, hi = _pair(name, value)
    if math.isnan(lo) or math.isnan(hi) or not lo < hi:
        raise InputError(f"{name} = [{lo}, {hi}] must have min < max")
    return lo, hi


def array_within(name: str, value: object, lo: float, hi: float) -> np.ndarray:
    """Return `value` as a float array; every entry finite and inside [lo, hi] (finite).

    Real numbers or arrays of them: the extremes are compared first (two reductions), the
    entry-wise checks with their messages only when that fails."""
    arr = None
    if isinstance(value, np.ndarray) and value.dtype.kind in "fiu":
        arr = value.astype(float, copy=False)
    elif isinstance(value, (float, int, np.floating, np.integer)) and not isinstance(
            value, (bool, np.bool_)):
        arr = np.asarray(value, dtype=float)
    if arr is not None and (arr.size == 0 or (lo <= arr.min() and arr.max() <= hi)):
        return arr
    arr = finite_array(name, value)     # raises for what is not an array of real numbers
    bad = (arr < lo) | (arr > hi)
    if not bad.any():
        return arr
    worst = float(arr[bad].flat[0])
    raise InputError(f"{name} = {worst!r} lies outside the joint range [{lo}, {hi}]")


def time_axis(name: str, value: object, batch: tuple[int, ...] = ()) -> np.ndarray:
    """Return times `value` >= 0 [s from the start state] as a float array with a last
    (time) axis: shape (T,) or broadcastable to batch + (T,)."""
    t = finite_array(name, value)
    if t.ndim == 0:
        raise InputError(f"{name} = {t} must be an array of times with a last (time) axis")
    if np.any(t < 0.0):
        raise InputError(f"{name} = {_fmt(t)} must be >= 0 (times from the start state)")
    try:
        np.broadcast_shapes(batch + (1,), t.shape)
    except ValueError as err:
        raise InputError(f"{name} has shape {t.shape}, which does not broadcast with the batch "
                         f"shape {batch} + (T,)") from err
    return t


def unit_vector(name: str, value: object, tol: float = 1e-9) -> np.ndarray:
    """Return `value` as a float array of unit vectors along the last axis."""
    arr = finite_array(name, value)
    norm = np.linalg.norm(arr, axis=-1)
    if np.any(np.abs(norm - 1.0) > tol):
        raise InputError(f"{name} = {_fmt(arr)} must have unit length (|{name}| = {_fmt(norm)})")
    return arr


def spd(name: str, value: object) -> np.ndarray:
    """Return `value` as a square array; it must be symmetric positive definite."""
    arr = finite_array(name, value)
    if arr.ndim < 2 or arr.shape[-1] != arr.shape[-2]:
        raise InputError(f"{name} has shape {arr.shape}, expected a square matrix")
    scale = max(1.0, float(np.max(np.abs(arr))))
    if np.any(np.abs(arr - np.swapaxes(arr, -1, -2)) > 1e-9 * scale):
        raise InputError(f"{name} = {_fmt(arr)} must be symmetric")
    if np.any(np.linalg.eigvalsh(arr) <= 0.0):
        raise InputError(f"{name} = {_fmt(arr)} must be positive definite")
    return arr
