"""Shared validators for user input, so that error messages stay uniform.

Each function checks one rule and raises `InputError` naming the parameter, its
value and the rule; it returns the (converted) value when the rule holds.
"""

from __future__ import annotations

import math

import numpy as np

from wambat.errors import InputError

__all__ = [
    "finite",
    "finite_array",
    "in_closed",
    "interval",
    "non_negative",
    "positive",
    "positive_int",
    "spd",
    "unit_vector",
]


# NumPy dtype kinds that are not numbers though float() reads them: str, bytes, bool
_NOT_NUMBERS = "USb"


def _fmt(value: object) -> str:
    arr = np.asarray(value)
    if arr.ndim == 0:
        return repr(arr.item())
    return np.array2string(arr, precision=6, threshold=12)


def finite(name: str, value: float) -> float:
    """Return `value` as a float; it must be a finite number (not a string or a bool, which
    `float` would read as one: "0.4", True)."""
    if isinstance(value, (str, bytes, bool, np.bool_)) or (
            isinstance(value, np.ndarray) and value.dtype.kind in _NOT_NUMBERS):
        raise InputError(f"{name} = {value!r} must be a number")
    try:
        x = float(value)
    except (TypeError, ValueError) as err:
        raise InputError(f"{name} = {value!r} must be a number") from err
    if not math.isfinite(x):
        raise InputError(f"{name} = {x!r} must be finite")
    return x


def finite_array(name: str, value: object,
                 shape: tuple[int | None, ...] | None = None, exact: bool = False) -> np.ndarray:
    """Return `value` as a float array; every entry finite, trailing shape `shape`.

    `None` in `shape` matches any length. The shape is checked on the trailing axes, or on
    all axes with `exact` (no leading batch axes allowed).
    """
    raw = value if isinstance(value, np.ndarray) else np.asarray(value)
    if raw.dtype.kind in _NOT_NUMBERS:      # strings or bools, which float() would read
        raise InputError(f"{name} = {value!r} must be an array of numbers")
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
    # a sum is finite exactly when every entry is, unless finite entries overflow it (then
    # the entries are tested one by one): one reduction instead of a mask and a reduction
    if arr.size and not math.isfinite(float(np.sum(arr))) and not np.all(np.isfinite(arr)):
        raise InputError(f"{name} = {_fmt(arr)} must be finite")
    return arr


def positive(name: str, value: float) -> float:
    """Return `value`; it must be finite and > 0."""
    x = finite(name, value)
    if x <= 0.0:
        raise InputError(f"{name} = {x!r} must be > 0")
    return x


def positive_int(name: str, value: object) -> int:
    """Return `value` as an int; it must be a whole number >= 1 (1, 25, 3.0; not 2.5, NaN,
    inf, None, "25" or True)."""
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    if not ok or not math.isfinite(value) or value != int(value) or value < 1:
        raise InputError(f"{name} = {value!r} must be an integer >= 1")
    return int(value)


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


def interval(name: str, value: object) -> tuple[float, float]:
    """Return `value` as (lo, hi); two finite numbers with lo < hi."""
    try:
        lo, hi = (float(v) for v in value)  # type: ignore[union-attr]
    except (TypeError, ValueError) as err:
        raise InputError(f"{name} = {value!r} must be a pair [min, max]") from err
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise InputError(f"{name} = [{lo}, {hi}] must be finite")
    if not lo < hi:
        raise InputError(f"{name} = [{lo}, {hi}] must have min < max")
    return lo, hi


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
