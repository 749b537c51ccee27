"""One interface for the flight predictors, chosen by name (the planner lets users choose).

`PREDICTORS[name].predict(p0, v0, omega, e_d, e_m, t, g=...) -> (p, v)` with p, v of shape
(..., T, 2); `PREDICTORS[name].trajectory(p0, v0, omega, e_d, e_m, t_end, g=...)` returns a
callable `traj(t) -> (p, v)` for times 0 ≤ t ≤ t_end broadcastable to (..., K), which the task
test (`wambat.prediction.crossing`) evaluates repeatedly without re-validating or re-integrating.

- "closed_form": the paper's Appendix C approximation, eqs. (80), (85).
- "rk4": fixed-step RK4 of (35) with quintic Hermite dense output (`wambat.model.flight.rk4`);
  run by its compiled twin `wambat.model.flight.rk4_numba` when numba imports (the same
  numbers; the NumPy code stays the reference of the tests), which also gives the task test
  its first crossing (`FlightPredictor.crossing`).
- "gravity": gravity only, eq. (32).

Horizons: every time asked of a predictor (`predict`'s t, `trajectory`'s t_end) is at most
`MAX_HORIZON` after the start state; a longer one is refused (InputError naming the value and
the constant) rather than integrated for hours (RK4 takes ⌈t / 2 ms⌉ steps) or extrapolated
far beyond the O(t³) closed form's reach.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial

import numpy as np

from wambat.errors import InputError
from wambat.model.flight import rk4_numba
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

__all__ = ["MAX_HORIZON", "PREDICTORS", "FlightPredictor", "check_horizon", "get_predictor"]

MAX_HORIZON = 10.0  # [s] longest prediction: a thrown or batted flight in a lab lasts < 3 s


def check_horizon(name: str, t) -> None:
    """InputError if a time in `t` [s] exceeds MAX_HORIZON (the shared validators check the rest:
    numbers, finite, >= 0)."""
    t = np.asarray(t)
    if t.dtype.kind not in "iuf":
        return
    finite = t[np.isfinite(t)]
    if finite.size and float(finite.max()) > MAX_HORIZON:
        raise InputError(f"{name} = {float(finite.max()):g} s is beyond the prediction horizon "
                         f"MAX_HORIZON = {MAX_HORIZON:g} s (no flight lasts that long)")


def _within_horizon(predict: Callable) -> Callable:
    """`predict` with its times t checked against MAX_HORIZON first."""

    def bounded(p0, v0, omega, e_d, e_m, t, *args, **kwargs):
        check_horizon("t", t)
        return predict(p0, v0, omega, e_d, e_m, t, *args, **kwargs)

    bounded.__name__ = getattr(predict, "__name__", "predict")
    bounded.__doc__ = predict.__doc__
    return bounded


@dataclass(frozen=True)
class FlightPredictor:
    """A named flight predictor.

    predict: (p0, v0, omega, e_d, e_m, t, g) -> (p, v), validated, t ≥ 0.
    evaluator: (FlightInputs, t_end batch array, g) -> traj, traj(t) -> (p, v); no validation.
    crossing: None, or a compiled first crossing of x = d_x for the task test:
    (FlightInputs, d_x, t_max batch array, n_grid, x_tol, max_refine, g) -> a
    `rk4_numba.FirstCrossing` (the search of `wambat.prediction.crossing`, its numbers).
    """

    name: str
    description: str
    predict: Callable
    evaluator: Callable[[FlightInputs, np.ndarray, float], Callable]
    crossing: Callable | None = None

    def trajectory(self, p0, v0, omega, e_d, e_m, t_end, g: float = GRAVITY) -> Callable:
        """A callable t -> (p, v) for the batch of start states, valid for 0 ≤ t ≤ t_end."""
        fi = flight_inputs(p0, v0, omega, e_d, e_m)
        t_end = finite_array("t_end", t_end)
        if np.any(t_end < 0.0):
            raise InputError(f"t_end = {t_end} must be >= 0")
        check_horizon("t_end", t_end)
        return self.evaluator(fi, np.broadcast_to(t_end, fi.batch).astype(float), g)


def _closed_form_evaluator(fi: FlightInputs, t_end: np.ndarray, g: float) -> Callable:
    return partial(closed_form_eval, fi, g=g)


def _gravity_evaluator(fi: FlightInputs, t_end: np.ndarray, g: float) -> Callable:
    return partial(gravity_only_eval, fi, g=g)


def _rk4_evaluator(fi: FlightInputs, t_end: np.ndarray, g: float) -> Callable:
    nodes = rk4_numba.integrate if rk4_numba.available() else integrate   # the same nodes
    return nodes(fi, t_end, DEFAULT_MAX_STEP, g)


def _rk4_crossing(fi: FlightInputs, d_x: np.ndarray, t_max: np.ndarray, n_grid: int,
                  x_tol: float, max_refine: int, g: float) -> rk4_numba.FirstCrossing:
    return rk4_numba.first_crossing(fi, d_x, t_max, n_grid, x_tol, max_refine, g,
                                    max_step=DEFAULT_MAX_STEP)


PREDICTORS: dict[str, FlightPredictor] = {
    "closed_form": FlightPredictor("closed_form", "Appendix C closed form, eqs. (80), (85)",
                             _within_horizon(closed_form), _closed_form_evaluator),
    "rk4": FlightPredictor("rk4", "fixed-step RK4 of eq. (35), quintic Hermite dense output",
                           _within_horizon(rk4_numba.rk4 if rk4_numba.available() else rk4),
                           _rk4_evaluator, _rk4_crossing if rk4_numba.available() else None),
    "gravity": FlightPredictor("gravity", "gravity only, eq. (32)", _within_horizon(gravity_only),
                         _gravity_evaluator),
}


def get_predictor(name: str) -> FlightPredictor:
    """The predictor called `name`; InputError listing the valid names otherwise."""
    try:
        return PREDICTORS[name]
    except (KeyError, TypeError):
        raise InputError(f"predictor = {name!r} is not one of {sorted(PREDICTORS)}") from None
