"""Checking the flight model and predictors on measured flights (issue 3, "Real flights").

Per flight class (one file of `wambat.flightdata`):
1. each flight alone: start state, e_d and k = e_m·ω by `fitting.fit_flights` (the model
   "fitted to that whole flight"); its state at `t_start` (0.1 s) is the ideal estimate;
2. the class: shared e_d, k (start states free) over all its flights, and, for comparison, the
   paper's linear fit (105) over the class with the start velocities of step 1 and ω = 1;
3. leave one out: shared e_d, k fitted on the other flights of the class;
4. each flight predicted from its state at t_start to its last pre-bounce sample with every
   predictor, using the leave-one-out coefficients; the error is the distance in the plane
   between the prediction and the measured last sample.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from wambat.errors import InputError
from wambat.fitting import FlightFit, Throw, fit_coefficients, fit_flights
from wambat.flight import PREDICTORS, rk4_trajectory
from wambat.flightdata import FlightClass, MeasuredFlight
from wambat.validate import positive

__all__ = ["ClassReport", "FlightPrediction", "validate_class"]

DEFAULT_START = 0.1  # time after the first sample at which predictions start [s]


@dataclass(frozen=True)
class FlightPrediction:
    """One flight: its own fit and the error of each predictor at the last pre-bounce sample."""

    name: str
    samples: int
    horizon: float  # prediction time [s]
    own_e_d: float
    own_k: float
    fit_rms: float  # rms residual of the flight's own fit [m]
    out_of_plane_rms: float  # [m]
    loo_e_d: float
    loo_k: float
    errors: dict  # predictor name -> error [m]


@dataclass(frozen=True)
class ClassReport:
    """Summary of one flight class; errors in metres."""

    name: str
    flights: int
    e_d: float
    k: float  # e_m·ω
    sigma_e_d: float
    sigma_k: float
    e_d_linear: float  # the paper's (105) over the class
    k_linear: float
    median_error: dict
    worst_error: dict
    per_flight: tuple[FlightPrediction, ...]


def _throw(f: MeasuredFlight) -> Throw:
    return Throw(f.t, f.positions)


def _subset(fit: FlightFit, keep: np.ndarray) -> FlightFit:
    return replace(fit, p0=fit.p0[keep], v0=fit.v0[keep])


def validate_class(cls: FlightClass, t_start: float = DEFAULT_START,
                   predictors: Sequence[str] = tuple(PREDICTORS),
                   progress: Callable[[], None] | None = None,
                   loss: str = "linear") -> ClassReport:
    """Fit and leave-one-out prediction errors of one flight class (see the module docstring).

    progress: called once per flight fit (for a progress bar).
    """
    t_start = positive("t_start", t_start)
    flights = list(cls.flights)
    if len(flights) < 2:
        raise InputError(f"class {cls.name!r} has {len(flights)} flights: leave-one-out needs >= 2")
    tick = progress or (lambda: None)
    throws = [_throw(f) for f in flights]
    own = []
    for th in throws:  # step 1
        own.append(fit_flights([th], loss=loss))
        tick()
    e_d_med = float(np.median([o.e_d for o in own]))
    k_med = float(np.median([o.k for o in own]))
    seed = FlightFit(p0=np.array([o.p0[0] for o in own]), v0=np.array([o.v0[0] for o in own]),
                     e_d=e_d_med, k=k_med, covariance=np.empty(0), sigma_e_d=np.nan,
                     sigma_k=np.nan, covariance_scaled=np.empty(0), residual_rms=np.empty(0),
                     success=True, message="")
    whole = fit_flights(throws, initial=seed, loss=loss)  # step 2
    tick()
    linear = fit_coefficients([Throw(th.t, th.positions, v0=o.v0[0], omega=1.0, p0=o.p0[0])
                               for th, o in zip(throws, own, strict=True)])
    per_flight = []
    for j, (f, o) in enumerate(zip(flights, own, strict=True)):  # steps 3, 4
        keep = np.arange(len(flights)) != j
        loo = fit_flights([throws[i] for i in np.flatnonzero(keep)], initial=_subset(whole, keep),
                          loss=loss)
        tick()
        horizon = float(f.t[-1] - t_start)
        if horizon <= 0.0:
            raise InputError(f"flight {f.name} ends at {f.t[-1]:.3f} s, before t_start = {t_start}")
        state = rk4_trajectory(o.p0[0], o.v0[0], 1.0, o.e_d, o.k, t_start, max_step=0.01)
        p_s, v_s = (x[0] for x in state(np.array([t_start])))
        errors = {}
        for name in predictors:
            p, _ = PREDICTORS[name].predict(p_s, v_s, 1.0, loo.e_d, loo.k, np.array([horizon]))
            errors[name] = float(np.linalg.norm(p[0] - f.positions[-1]))
        per_flight.append(FlightPrediction(
            f.name, int(f.t.shape[0]), horizon, o.e_d, o.k, float(o.residual_rms[0]),
            float(np.sqrt(np.mean(f.out_of_plane**2))), loo.e_d, loo.k, errors))
    errs = {n: np.array([fp.errors[n] for fp in per_flight]) for n in predictors}
    return ClassReport(
        cls.name, len(flights), whole.e_d, whole.k, whole.sigma_e_d, whole.sigma_k,
        linear.e_d, linear.e_m,
        {n: float(np.median(e)) for n, e in errs.items()},
        {n: float(np.max(e)) for n, e in errs.items()}, tuple(per_flight))
