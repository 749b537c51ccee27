"""Validation and broadcasting of the inputs every predictor shares (internal)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from wambat.errors import InputError
from wambat.validate import finite_array

__all__ = ["FlightInputs", "broadcast_inputs", "flight_inputs"]


@dataclass(frozen=True)
class FlightInputs:
    """Start states and coefficients broadcast to one batch shape `batch`.

    p0, v0: batch + (2,) [m, m/s]; omega, e_d, e_m: batch.
    """

    p0: np.ndarray
    v0: np.ndarray
    omega: np.ndarray
    e_d: np.ndarray
    e_m: np.ndarray

    @property
    def batch(self) -> tuple[int, ...]:
        return self.omega.shape


def flight_inputs(p0: ArrayLike, v0: ArrayLike, omega: ArrayLike, e_d: ArrayLike,
                  e_m: ArrayLike) -> FlightInputs:
    """Validate (finite; e_d ≥ 0) and broadcast the start state and coefficients."""
    p0 = finite_array("p0", p0, shape=(2,))
    v0 = finite_array("v0", v0, shape=(2,))
    omega = finite_array("omega", omega)
    e_d = finite_array("e_d", e_d)
    e_m = finite_array("e_m", e_m)
    if np.any(e_d < 0.0):
        raise InputError(f"e_d = {e_d} must be >= 0 (drag opposes the velocity)")
    try:
        batch = np.broadcast_shapes(p0.shape[:-1], v0.shape[:-1], omega.shape, e_d.shape,
                                    e_m.shape)
    except ValueError as err:
        raise InputError(
            f"shapes do not broadcast: p0 {p0.shape}, v0 {v0.shape}, omega {omega.shape}, "
            f"e_d {e_d.shape}, e_m {e_m.shape}") from err
    return FlightInputs(
        p0=np.broadcast_to(p0, batch + (2,)), v0=np.broadcast_to(v0, batch + (2,)),
        omega=np.broadcast_to(omega, batch), e_d=np.broadcast_to(e_d, batch),
        e_m=np.broadcast_to(e_m, batch))


def broadcast_inputs(p0: ArrayLike, v0: ArrayLike, omega: ArrayLike, e_d: ArrayLike,
                     e_m: ArrayLike) -> FlightInputs:
    """Broadcast without validation (internal callers whose values are already checked)."""
    p0, v0, *rest = (np.asarray(x, dtype=float) for x in (p0, v0, omega, e_d, e_m))
    batch = np.broadcast_shapes(p0.shape[:-1], v0.shape[:-1], *(x.shape for x in rest))
    return FlightInputs(np.broadcast_to(p0, batch + (2,)), np.broadcast_to(v0, batch + (2,)),
                        *(np.broadcast_to(x, batch) for x in rest))
