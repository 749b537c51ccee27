"""One interface for the flight predictors, chosen by name (the planner lets users choose).

`PREDICTORS[name].predict(p0, v0, omega, e_d, e_m, t, g=...) -> (p, v)` with p, v of shape
(..., T, 2); `PREDICTORS[name].trajectory(p0, v0, omega, e_d, e_m, t_end, g=...)` returns a
callable `traj(t) -> (p, v)` for times 0 ≤ t ≤ t_end broadcastable to (..., K), which the task
test (`wambat.prediction.crossing`) evaluates repeatedly without re-validating or re-integrating.

- "closed_form": the paper's Appendix C approximation, eqs. (80), (85).
- "rk4": fixed-step RK4 of (35) with quintic Hermite dense output (`wambat.model.flight.rk4`).
- "gravity": gravity only, eq. (32).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial

import numpy as np

from wambat.errors import InputError
from wambat.model.flight._inputs import FlightInputs, flight_inputs
from wambat.model.flight.closed_form import (
    closed_form,
    closed_form_eval,
    gravity_only,
    gravity_only_eval,
)
from wambat.model.flight.dynamics import GRAVITY
from wambat.model.flight.rk4 import DEFAULT_MAX_STEP, integrate, rk4
from wambat.validate import finite_array

__all__ = ["PREDICTORS", "FlightPredictor", "get_predictor"]


@dataclass(frozen=True)
class FlightPredictor:
    """A named flight predictor.

    predict: (p0, v0, omega, e_d, e_m, t, g) -> (p, v), validated, t ≥ 0.
    evaluator: (FlightInputs, t_end batch array, g) -> traj, traj(t) -> (p, v); no validation.
    """

    name: str
    description: str
    predict: Callable
    evaluator: Callable[[FlightInputs, np.ndarray, float], Callable]

    def trajectory(self, p0, v0, omega, e_d, e_m, t_end, g: float = GRAVITY) -> Callable:
        """A callable t -> (p, v) for the batch of start states, valid for 0 ≤ t ≤ t_end."""
        fi = flight_inputs(p0, v0, omega, e_d, e_m)
        t_end = finite_array("t_end", t_end)
        if np.any(t_end < 0.0):
            raise InputError(f"t_end = {t_end} must be >= 0")
        return self.evaluator(fi, np.broadcast_to(t_end, fi.batch).astype(float), g)


def _closed_form_evaluator(fi: FlightInputs, t_end: np.ndarray, g: float) -> Callable:
    return partial(closed_form_eval, fi, g=g)


def _gravity_evaluator(fi: FlightInputs, t_end: np.ndarray, g: float) -> Callable:
    return partial(gravity_only_eval, fi, g=g)


def _rk4_evaluator(fi: FlightInputs, t_end: np.ndarray, g: float) -> Callable:
    return integrate(fi, t_end, DEFAULT_MAX_STEP, g)


PREDICTORS: dict[str, FlightPredictor] = {
    "closed_form": FlightPredictor("closed_form", "Appendix C closed form, eqs. (80), (85)",
                             closed_form, _closed_form_evaluator),
    "rk4": FlightPredictor("rk4", "fixed-step RK4 of eq. (35), quintic Hermite dense output",
                     rk4, _rk4_evaluator),
    "gravity": FlightPredictor("gravity", "gravity only, eq. (32)", gravity_only,
                         _gravity_evaluator),
}


def get_predictor(name: str) -> FlightPredictor:
    """The predictor called `name`; InputError listing the valid names otherwise."""
    try:
        return PREDICTORS[name]
    except (KeyError, TypeError):
        raise InputError(f"predictor = {name!r} is not one of {sorted(PREDICTORS)}") from None
