"""Checking the flight model and predictors on measured flights (issue 3, "Real flights").

Per flight class (one file of `wambat.prediction.flight_data`):
1. each flight alone: start state, e_d and k = e_m·ω by `fitting.fit_flights` (the model
   "fitted to that whole flight"); its state at `t_start` (0.1 s) is the ideal estimate.
   Samples further than `outlier_gate` (10 mm, ≈ 7σ of the 1.3 mm noise) from that fit are
   tracking outliers: they are dropped and the flight is refitted (never the last sample, which
   is the prediction target);
2. the class: shared e_d, k (start states free) over all its flights, and, for comparison, the
   paper's linear fit (105) over the class with the start velocities of step 1 and ω = 1;
3. leave one out: shared e_d, k fitted on the other flights of the class;
4. each flight predicted from its state at t_start to its last pre-bounce sample with every
   predictor, using the leave-one-out coefficients; the error is the distance in the plane
   between the prediction and the measured last sample.

For diagnosis each flight is also predicted by the reference integration of (35)
(`flight.simulate_reference`, DOP853) with the same leave-one-out coefficients, which separates
the predictor's own error from the model's, and by RK4 with its own coefficients (step 1), which
no predictor can know (the floor that the class-coefficient scatter sits on), and with its own
e_d but the leave-one-out k, and the reverse, to split the error between drag and lift. The
class report gives the bootstrap standard error of the RK4 median (2000 seeded resamples).

With `chain` settings, the class is also run through the estimator the planner has
(`wambat.estimation.real_chain`): each flight's samples up to each plan time, the leave-one-out
coefficients, predicted to the same last sample, beside the ideal-state figure (issue 17); and,
for comparison, the same chain as the issue first measured it (no residual template, R = the
paper's 1.11e-5 m²) in `chain_baseline`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from wambat.errors import InputError
from wambat.estimation.real_chain import ChainFlight, ChainSettings, ChainSummary, run_chain
from wambat.model.flight import rk4_trajectory, simulate_reference
from wambat.prediction import PREDICTORS
from wambat.prediction.fitting import FlightFit, Throw, fit_coefficients, fit_flights
from wambat.prediction.flight_data import FlightClass, MeasuredFlight, regular_times
from wambat.validate import positive

__all__ = ["CLOCKS", "ClassReport", "FlightPrediction", "validate_class"]

DEFAULT_START = 0.1  # time after the first sample at which predictions start [s]
DEFAULT_OUTLIER_GATE = 0.01  # a sample this far from its flight's own fit is dropped [m]
MIN_CHAIN_FLIGHTS = 3  # the chain's leave-one-out prior spread needs two other flights
CLOCKS = ("frame", "stamps")  # time base: the frame clock (`flightdata.regular_times`) or raw


def _on_clock(f: MeasuredFlight, clock: str) -> MeasuredFlight:
    """The flight on the chosen time base (the frame clock only where it could be inferred)."""
    if f.stamps is None:
        return f
    if clock == "stamps":
        return replace(f, t=f.stamps, regular=False)
    t, _, ok = regular_times(f.stamps)
    return replace(f, t=t, regular=True) if ok else replace(f, t=f.stamps, regular=False)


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
    dropped: int = 0  # samples dropped by the outlier gate
    own_coefficients_error: float = float("nan")  # RK4 with the flight's own e_d, k [m]
    regular_clock: bool = False  # times are the frame clock (`flightdata.regular_times`)
    own_e_d_error: float = float("nan")  # RK4 with own e_d, leave-one-out k [m]
    own_k_error: float = float("nan")  # RK4 with leave-one-out e_d, own k [m]
    reference_error: float = float("nan")  # the reference integration of (35), LOO coefficients
    rk4_to_reference: float = float("nan")  # distance between the RK4 and reference predictions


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
    own_e_d_std: float = float("nan")  # spread of the flights' own e_d
    own_k_std: float = float("nan")
    median_own_coefficients_error: float = float("nan")  # [m]
    median_own_e_d_error: float = float("nan")  # [m]
    median_own_k_error: float = float("nan")  # [m]
    median_error_bootstrap_se: float = float("nan")  # of the RK4 median [m]
    median_reference_error: float = float("nan")  # the reference integration of (35) [m]
    max_rk4_to_reference: float = float("nan")  # largest RK4 − reference distance [m]
    chain: tuple[ChainSummary, ...] = ()  # the estimator's chain per plan time (issue 17)
    chain_baseline: tuple[ChainSummary, ...] = ()  # the same without the corrections
    chain_note: str = ""  # why the chain was not run (too few flights), else empty
    chain_input: tuple[ChainFlight, ...] = ()  # the flights as the chain takes them (studies)


def _throw(f: MeasuredFlight) -> Throw:
    return Throw(f.t, f.positions)


def _own_fit(th: Throw, gate: float | None, loss: str):
    """The flight's own fit, refitted without the samples further than `gate` from it.

    Returns (fit, throw used, number of samples dropped); the last sample is always kept.
    """
    own = fit_flights([th], loss=loss)
    if gate is None:
        return own, th, 0
    p, _ = rk4_trajectory(own.p0[0], own.v0[0], 1.0, own.e_d, own.k, th.t[-1] - th.t[0],
                          max_step=0.01)(th.t - th.t[0])
    keep = np.linalg.norm(p - th.positions, axis=-1) <= gate
    keep[-1] = True
    if keep.all():
        return own, th, 0
    kept = Throw(th.t[keep], th.positions[keep])
    return fit_flights([kept], initial=own, loss=loss), kept, int((~keep).sum())


def _subset(fit: FlightFit, keep: np.ndarray) -> FlightFit:
    return replace(fit, p0=fit.p0[keep], v0=fit.v0[keep])


def validate_class(cls: FlightClass, t_start: float = DEFAULT_START,
                   predictors: Sequence[str] = tuple(PREDICTORS),
                   progress: Callable[[], None] | None = None,
                   loss: str = "linear",
                   outlier_gate: float | None = DEFAULT_OUTLIER_GATE,
                   clock: str = "frame", chain: ChainSettings | None = None) -> ClassReport:
    """Fit and leave-one-out prediction errors of one flight class (see the module docstring).

    progress: called once per flight fit (for a progress bar). outlier_gate [m]: None keeps
    every sample. clock: "frame" times the samples by the camera's frame clock inferred from
    the stamps (`flightdata.regular_times`; the stamps jitter by ≈ 0.3 ms), "stamps" by the
    recorded stamps. chain: also run the estimator's chain with these settings (and its
    uncorrected baseline).
    """
    if clock not in CLOCKS:
        raise InputError(f"clock = {clock!r} is not one of {list(CLOCKS)}")
    t_start = positive("t_start", t_start)
    if outlier_gate is not None:
        outlier_gate = positive("outlier_gate", outlier_gate)
    flights = [_on_clock(f, clock) for f in cls.flights]
    if len(flights) < 2:
        raise InputError(f"class {cls.name!r} has {len(flights)} flights: leave-one-out needs >= 2")
    tick = progress or (lambda: None)
    own, throws, dropped = [], [], []
    for f in flights:  # step 1
        o, th, n_drop = _own_fit(_throw(f), outlier_gate, loss)
        own.append(o)
        throws.append(th)
        dropped.append(n_drop)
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
    per_flight, chain_flights = [], []
    for j, (f, o) in enumerate(zip(flights, own, strict=True)):  # steps 3, 4
        keep = np.arange(len(flights)) != j
        loo = fit_flights([throws[i] for i in np.flatnonzero(keep)], initial=_subset(whole, keep),
                          loss=loss)
        tick()
        horizon = float(f.t[-1] - t_start)
        if horizon <= 0.0:
            raise InputError(f"flight {f.name} ends at {f.t[-1]:.3f} s, before t_start = {t_start}")
        state = rk4_trajectory(o.p0[0], o.v0[0], 1.0, o.e_d, o.k, t_start, max_step=0.01)
        chain_flights.append(ChainFlight(
            f.name, f.t, f.positions, loo.e_d, loo.k,
            _shifted(rk4_trajectory(o.p0[0], o.v0[0], 1.0, o.e_d, o.k, f.t[-1], max_step=0.01),
                     float(throws[j].t[0])),
            float(np.std([own[i].e_d for i in np.flatnonzero(keep)])),
            float(np.std([own[i].k for i in np.flatnonzero(keep)])), o.e_d, o.k))
        p_s, v_s = (x[0] for x in state(np.array([t_start])))
        errors, ends = {}, {}
        for name in predictors:
            p, _ = PREDICTORS[name].predict(p_s, v_s, 1.0, loo.e_d, loo.k, np.array([horizon]))
            ends[name] = p[0]
            errors[name] = float(np.linalg.norm(p[0] - f.positions[-1]))
        p_ref = simulate_reference(p_s, v_s, 1.0, loo.e_d, loo.k, np.array([horizon]))[0][0]
        if "rk4" not in ends:
            ends["rk4"] = PREDICTORS["rk4"].predict(p_s, v_s, 1.0, loo.e_d, loo.k,
                                                    np.array([horizon]))[0][0]
        p_own, _ = PREDICTORS["rk4"].predict(p_s, v_s, 1.0, np.array([o.e_d, o.e_d, loo.e_d]),
                                             np.array([o.k, loo.k, o.k]), np.array([horizon]))
        own_err = np.linalg.norm(p_own[:, 0] - f.positions[-1], axis=-1)
        per_flight.append(FlightPrediction(
            f.name, int(f.t.shape[0]), horizon, o.e_d, o.k, float(o.residual_rms[0]),
            float(np.sqrt(np.mean(f.out_of_plane**2))), loo.e_d, loo.k, errors, dropped[j],
            float(own_err[0]), bool(f.regular), float(own_err[1]), float(own_err[2]),
            float(np.linalg.norm(p_ref - f.positions[-1])),
            float(np.linalg.norm(ends["rk4"] - p_ref))))
    errs = {n: np.array([fp.errors[n] for fp in per_flight]) for n in predictors}
    summaries: tuple[ChainSummary, ...] = ()
    baseline: tuple[ChainSummary, ...] = ()
    chain_note = ""
    if chain is not None and len(flights) < MIN_CHAIN_FLIGHTS:
        chain_note = (f"chain not run: {len(flights)} flights; the online coefficients' prior "
                      f"spread comes from the other flights, which needs >= {MIN_CHAIN_FLIGHTS}")
    elif chain is not None:
        summaries = run_chain(chain_flights, chain)[0]
        baseline = run_chain(chain_flights, replace(chain, calibrate_noise=False,
                                                    residual_template=False,
                                                    online_coefficients=False,
                                                    noise_profile=False,
                                                    noise_correlation=False))[0]
    return ClassReport(
        cls.name, len(flights), whole.e_d, whole.k, whole.sigma_e_d, whole.sigma_k,
        linear.e_d, linear.e_m,
        {n: float(np.median(e)) for n, e in errs.items()},
        {n: float(np.max(e)) for n, e in errs.items()}, tuple(per_flight),
        float(np.std([o.e_d for o in own])), float(np.std([o.k for o in own])),
        float(np.median([fp.own_coefficients_error for fp in per_flight])),
        float(np.median([fp.own_e_d_error for fp in per_flight])),
        float(np.median([fp.own_k_error for fp in per_flight])),
        _median_se(errs["rk4"]) if "rk4" in errs else float("nan"),
        float(np.median([fp.reference_error for fp in per_flight])),
        float(np.max([fp.rk4_to_reference for fp in per_flight])), summaries, baseline, chain_note,
        tuple(chain_flights))


def _shifted(traj, t0: float):
    """The own fit (from its first kept sample at t0) as a function of the flight's time."""
    return lambda t: traj(np.asarray(t, dtype=float) - t0)


def _median_se(errors: np.ndarray, resamples: int = 2000) -> float:
    """Bootstrap standard error of the median of `errors` (seeded, reproducible)."""
    rng = np.random.default_rng(42)
    idx = rng.integers(0, errors.shape[0], (resamples, errors.shape[0]))
    return float(np.std(np.median(errors[idx], axis=1)))
