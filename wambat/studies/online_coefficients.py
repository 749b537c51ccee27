"""Online estimation of the drag and lift constants e_d, e_m during the incoming flight.

Section 9.1 of the paper proposes estimating e_d and e_m online, "making it part of the state
estimation", instead of in advance over many throws (Appendix G). Here the flight EKF's state
is augmented to x = (p, v, e_d, e_m) with ė_d = ė_m = 0 (`EKFSettings(estimate_coefficients=
True)`, the columns ∂v̇/∂e_d = -‖v‖v and ∂v̇/∂e_m = ω v⊥ in N), started from a weak prior.

`coefficient_study` compares, on synthetic flights with known coefficients, after n frames:
- "online": the augmented EKF's estimate at frame n;
- "offline_105": the paper's linear least squares (105) on the closed form (85) over the same
  n frames (`wambat.prediction.fitting.fit_coefficients`), given the true v⁽⁰⁾ and ω⁽⁰⁾ at the
  first frame
  (the paper takes them from its EKF; the truth is the best case for the fit);
- "offline_nls": the nonlinear least squares of the start state and (e_d, e_m·ω) on the
  accurate model (35) over the same frames (`wambat.prediction.fitting.fit_flights`).
Flights use constant spin here (so that e_m·ω is one constant for the offline fits).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from wambat.estimation.ekf import EKFSettings
from wambat.estimation.hybrid import HybridEstimator, HybridSettings
from wambat.output import Progress
from wambat.sim.synthetic import SyntheticFlight, synthetic_flight

__all__ = ["CoefficientTrack", "coefficient_study", "track_coefficients"]

TABLE2 = {"pingpong": (0.1064, 0.0149), "dumbbell": (0.0738, 0.0016), "square": (0.0353, 0.0002)}


@dataclass(frozen=True)
class CoefficientTrack:
    """The augmented EKF's coefficient estimates after every frame of one flight."""

    e_d: np.ndarray          # (T,) nan before initialisation
    e_m: np.ndarray          # (T,)
    sigma_e_d: np.ndarray    # (T,)
    sigma_e_m: np.ndarray    # (T,)


def track_coefficients(flight: SyntheticFlight, settings: HybridSettings) -> CoefficientTrack:
    """Run the hybrid estimator with the augmented EKF over `flight`, recording (e_d, e_m)."""
    if not settings.ekf.estimate_coefficients:
        settings = replace(settings, ekf=replace(settings.ekf, estimate_coefficients=True))
    est = HybridEstimator(settings)
    out = np.full((4, flight.t.size), math.nan)
    for k in range(flight.t.size):
        e = est.update(flight.t[k], flight.z[k], flight.angle[k])
        if e.initialized:
            out[:, k] = e.e_d, e.e_m, *e.coefficient_sigma
    return CoefficientTrack(*out)


def _stats(err: Sequence[float] | np.ndarray) -> dict | None:
    a = np.abs(np.asarray(err, dtype=float))
    if not np.all(np.isfinite(a)):
        return None  # e_m is not observable without spin (the ping-pong ball's ω is 0)
    return {"median": float(np.median(a)), "p95": float(np.percentile(a, 95))}


def coefficient_study(n_flights: int = 20, frames: Sequence[int] = (20, 40, 60, 85),
                      objects: Sequence[str] = ("pingpong", "dumbbell", "square"),
                      seed: int = 42, offline: bool = True,
                      progress_enabled: bool = False) -> dict:
    """Errors of e_d (relative) and e_m (absolute) vs the number of frames, per object and method.

    Returns {object: {"e_d_true", "e_m_true", "frames", method: {"e_d_rel": [stats per n],
    "e_m_abs": [...]}}}, stats = {"median", "p95"} of |error| over the flights.
    """
    from wambat.prediction.fitting import Throw, fit_coefficients, fit_flights

    rng = np.random.default_rng(seed)
    frames = [int(n) for n in frames]
    n_total = max(frames)
    result = {}
    bar = Progress("coefficient study", len(objects) * n_flights, progress_enabled)
    for name in objects:
        e_d, e_m = TABLE2[name]
        settings = HybridSettings(ekf=EKFSettings(e_d=e_d, e_m=e_m, estimate_coefficients=True),
                                  track_spin=name != "pingpong")
        errs: dict[str, dict[str, list[list[float]]]] = {
            m: {"e_d": [[] for _ in frames], "e_m": [[] for _ in frames]}
                for m in (("online", "offline_105", "offline_nls") if offline else ("online",))}
        for _ in range(n_flights):
            fl = synthetic_flight(rng, e_d, e_m, object_name=name, n_frames=n_total,
                                  spin_decay=None)
            track = track_coefficients(fl, settings)
            for j, n in enumerate(frames):
                errs["online"]["e_d"][j].append(track.e_d[n - 1] / e_d - 1.0)
                no_spin = math.nan if fl.omega[0] == 0.0 else 0.0
                errs["online"]["e_m"][j].append(track.e_m[n - 1] - e_m + no_spin)
                if not offline:
                    continue
                omega = float(fl.omega[0])
                throw = Throw(t=fl.t[:n], positions=fl.z[:n], v0=fl.v[0],
                              omega=omega if omega != 0.0 else 1.0)
                fit = fit_coefficients(throw)                     # eq. (105)
                errs["offline_105"]["e_d"][j].append(fit.e_d / e_d - 1.0)
                errs["offline_105"]["e_m"][j].append(fit.e_m - e_m + no_spin)
                nls = fit_flights([Throw(t=fl.t[:n], positions=fl.z[:n])], e_d0=0.05)
                errs["offline_nls"]["e_d"][j].append(nls.e_d / e_d - 1.0)
                em_nls = nls.k / omega if omega != 0.0 else math.nan
                errs["offline_nls"]["e_m"][j].append(em_nls - e_m)
            bar.update()
        result[name] = {"e_d_true": e_d, "e_m_true": e_m, "frames": frames, **{
            m: {"e_d_rel": [_stats(x) for x in d["e_d"]],
                "e_m_abs": [_stats(x) for x in d["e_m"]]} for m, d in errs.items()}}
    bar.close()
    return result
