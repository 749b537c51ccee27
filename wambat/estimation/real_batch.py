"""The chain on the measured flights with the batch MAP estimator instead of the EKF (issue 17).

Per flight and plan time t_p: the flight's samples up to t_p (never the target sample), as the
EKF chain feeds them (`real_chain.prepare`: the other flights' residual template subtracted,
their R(t) scaled on their NIS), go to `wambat.estimation.batch.map_fit` with the EKF chain's
noise model (R(t), the AR(1) correlation times from the other flights,
`leave_one_out_correlation_times`) and its class prior on (e_d, k) (the other flights' values
and spread, × `coefficient_prior_scale`): the estimator the Cramér–Rao floor bounds, with the
floor's own whitening. Each plan time's fit starts from the previous one's θ̂ (as a planner
refitting every cycle would). θ̂ is carried by the RK4 predictor of (35) to the target sample;
the ChainPoint's NEES and NIS come from the Laplace covariance and the whitened χ²
(`nis_sum` is the χ² of the samples kept, `nis_frames` their count, so `mean_nis` is about
2 − 6/n when the noise model holds: six parameters fitted to n samples). `converged`
(Algorithm 1 line 6, a frame-by-frame test) is not tested here and reported False. Wall
time per `map_fit` call is recorded.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from wambat.estimation.batch import map_fit, predict
from wambat.estimation.correlated import leave_one_out_correlation_times
from wambat.estimation.real_chain import (
    ChainFlight,
    ChainPoint,
    ChainSettings,
    ChainSummary,
    _residuals,
    effective_settings,
    predictive_prior,
    prepare,
    summarize_chain,
)
from wambat.estimation.walk import leave_one_out_drift_rates, split_drift
from wambat.model.flight import rk4

__all__ = ["BatchChain", "batch_chain", "noise_dof_from_flights"]

MAD_TO_SIGMA = 1.4826
MIN_NOISE_DOF = 2.5   # ν > 2 (a finite variance, as the chain's calibrated R(t) assumes)


@dataclass(frozen=True)
class BatchChain:
    """Per plan time the class summary; per flight its points; the wall time of each fit [s]."""

    summaries: tuple[ChainSummary, ...]
    points: tuple[tuple[ChainPoint, ...], ...]
    fit_seconds: tuple[float, ...]


def _point(f: ChainFlight, t_p: float, idx: np.ndarray, fit, var_last: np.ndarray
           ) -> ChainPoint:
    t_e, t_target = float(f.t[idx[-1]]), float(f.t[-1])
    p_e, v_e, P = predict(fit, t_e - float(f.t[0]))
    p_t, _, P_t = predict(fit, t_target - float(f.t[0]))
    p_own, v_own = (a[0] for a in f.own(np.array([t_e])))
    u = v_own / np.linalg.norm(v_own)
    p_ideal, _ = rk4(p_own, v_own, 1.0, f.e_d, f.k, np.array([t_target - t_e]))
    d = np.concatenate([p_e - p_own, v_e - v_own])
    miss = p_t - f.z[-1]
    S = P_t[:2, :2] + np.diag(var_last)
    return ChainPoint(
        t_p, t_e, False, float(np.linalg.norm(miss)),
        float(np.linalg.norm(p_ideal[0] - f.z[-1])), float((v_e - v_own) @ u),
        float(math.sqrt(u @ P[2:, 2:] @ u)), float(d @ np.linalg.solve(P, d)),
        float(math.sqrt(np.trace(P_t[:2, :2]))), float(miss @ np.linalg.solve(S, miss)),
        fit.chi2, fit.samples, False, fit.gated, 0, float(np.median(var_last)))


def noise_dof_from_flights(flights: Sequence[ChainFlight], window: float = 0.25) -> list[float]:
    """Per flight j, the degrees of freedom ν of a Student's t fitted (maximum likelihood, loc 0,
    free scale) to the other flights' own-fit residuals over t ≤ window [s], each flight's
    standardized by its own robust scale (1.4826 MAD per coordinate): the class's tails."""
    from scipy.stats import t as student_t
    std = []
    for f in flights:
        r = _residuals(f)[f.t <= window]
        std.append((r / (MAD_TO_SIGMA * np.median(np.abs(r), axis=0))).ravel())
    out = []
    for j in range(len(flights)):
        pooled = np.concatenate([u for i, u in enumerate(std) if i != j])
        out.append(float(max(student_t.fit(pooled, floc=0.0)[0], MIN_NOISE_DOF)))
    return out


def batch_chain(flights: Sequence[ChainFlight], settings: ChainSettings | None = None,
                student_prior: bool = False, coefficient_drift: bool = False,
                student_noise: bool = False) -> BatchChain:
    """The batch chain over one class (≥ 2 flights, leave-one-out), with the Cramér–Rao floor
    and the own-coefficient diagnostic of `real_chain.run_chain` when the flights carry own
    coefficients. Uses settings' plan_times, residual_template, noise_profile,
    calibrate_noise, noise_correlation, gate_chi2 and coefficient_prior_scale (and
    predictive_prior); student_prior: the coefficients' prior is the predictive Student's t of
    the other flights (`predictive_prior`: ν = m − 1, scale × √((m + 1)/(m − 1))), which
    replaces the prior's scale factors; coefficient_drift: the model's e_d, k change along the
    flight at the other flights' mean split-fit rate (`walk.leave_one_out_drift_rates`), the
    class prior's mean taken as the value at the other flights' mean half-span; student_noise:
    Student's t measurements with ν from the other flights' residuals
    (`noise_dof_from_flights`)."""
    s = effective_settings(settings or ChainSettings(), len(flights))
    zs, var = prepare(flights, s)
    taus = (leave_one_out_correlation_times([f.t for f in flights],
                                            [_residuals(f) for f in flights])
            if s.noise_correlation else [(0.0, 0.0)] * len(flights))
    dof, widen = predictive_prior(len(flights) - 1) if student_prior else (math.inf, 1.0)
    c = widen if student_prior else s.coefficient_prior_scale
    rates = (leave_one_out_drift_rates([split_drift(f.t, f.z, (f.e_d, f.k)) for f in flights])
             if coefficient_drift else [(0.0, 0.0, 0.0)] * len(flights))
    dofs = noise_dof_from_flights(flights) if student_noise else [math.inf] * len(flights)
    per_flight, seconds = [], []
    for f, z, v, tau, (r_ed, r_k, mid), nu in zip(flights, zs, var, taus, rates, dofs,
                                                    strict=True):
        v2 = v if v.ndim == 2 else np.stack([v, v], axis=1)
        prior = (f.e_d - r_ed * mid, c * f.e_d_sigma, f.k - r_k * mid, c * f.k_sigma)
        theta, row = None, []
        for t_p in sorted(s.plan_times):
            idx = np.flatnonzero((f.t <= t_p + 1e-9) & (np.arange(f.t.size) < f.t.size - 1))
            start = time.perf_counter()
            fit = map_fit(f.t[idx], z[idx], v2[idx], prior, tau, s.gate_chi2, theta, dof,
                          (r_ed, r_k), nu)
            seconds.append(time.perf_counter() - start)
            theta = fit.theta
            row.append(_point(f, t_p, idx, fit, v2[-1]))
        per_flight.append(tuple(row))
    summaries = summarize_chain(flights, zs, var, s, taus, per_flight)
    return BatchChain(summaries, tuple(per_flight), tuple(seconds))
