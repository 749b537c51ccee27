"""The estimator on measured flights: what the planner knows at a plan time (issue 17).

For each flight of a class and each plan time t_p (0.10, 0.15, 0.20 s after the first sample)
the flight's samples up to t_p go, in order, to a `HybridEstimator` (no angles: ω_o input 1, so
that e_m stands for the product e_m·ω; the class coefficients e_d, e_m·ω fitted on the other
flights), and its estimate at the last of those samples is predicted by the RK4 predictor of
(35) to the flight's last pre-bounce sample; the error is the distance there. Beside it:
the "ideal" error from the flight's own whole-flight fit at the same time (the hindsight state
of `wambat.prediction.real_flights`), the velocity bias along the track against that fit, the
filter's σ, its NIS and NEES (4-D, against the whole-flight fit), convergence and gating.

Two corrections measured on these flights (docs/estimation.md, "Measured flights: the chain"):

- `residual_template`: every class shows the same systematic residual against its own fits
  in the first 0.2 s (along the track +1.5 mm, then -1.5 mm, then +1 mm: a class-wide wiggle
  of the tracker or the launch, not white noise). Its median over the *other* flights of the
  class, at the same time since the first sample, is subtracted from the flight's samples
  before the filter sees them (leave-one-out, like the coefficients).
- `calibrate_noise`: the noise's scale from the data. With q = 0 and the diffuse P₀ the
  filter's estimate hardly depends on the scale of R and its NIS is proportional to 1/scale, so
  R · mean NIS(R) / 2 over the other flights' frames makes the mean NIS 2 (leave-one-out).
- `noise_profile`: the measurement noise as a function of time since the first sample, from
  the other flights: in 20 ms bins the robust scatter (1.4826 MAD) of their own-fit residuals
  about their median there; the samples near the launcher are noisier (2-3.6 mm sd in the
  first 0.13 s against about 1 mm after 0.17 s). Each sample's variance goes to `update`.
- `noise_correlation`: the residuals are correlated from frame to frame (lag-one ρ up to
  0.27 along the track); AR(1) noise inside the EKF (`wambat.estimation.correlated`, measurement
  differencing) with τ_x, τ_y from the other flights' lag-one correlation (leave-one-out)
  brings the 4-D NEES at 0.15 s into its band for no spin and robot, backspin to its edge
  (docs, "Third pass").
- `online_coefficients`: e_d and k = e_m·ω in the filter's state (Section 9.1) with the
  leave-one-out class values as prior mean and the spread of the other flights' own fits as
  prior σ, so that the covariance carries the flight-to-flight coefficient scatter (with
  fixed coefficients and the calibrated R the 4-D NEES against the whole-flight fit was 4-14,
  over-confident); the prediction uses the coefficients in the state.

Measured and kept as options (off; docs/estimation.md, "The floor at 0.15 s"): `launch_prior`,
the filter started from the other flights' own-fit launch states and coefficients (mean and a
multiple of their covariance) instead of the five-frame fit; `process_noise`. Reported beside
the chain when the flights carry their own coefficients: the same filter with those fixed
(hindsight, the floor's state part) and the floor √(state part² + ideal²) per flight, and
the Cramér–Rao floor (`wambat.estimation.floor`) with the chain's noise model.

Only samples up to t_p of the flight itself and the other flights' fits are used.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np
from scipy.stats import chi2

from wambat.errors import InputError
from wambat.estimation.correlated import leave_one_out_correlation_times
from wambat.estimation.ekf import DEFAULT_GATE_CHI2, PAPER_R, EKFSettings, FrameStatus
from wambat.estimation.floor import FloorPoint, bound, summarize_floor
from wambat.estimation.hybrid import HybridEstimator, HybridSettings
from wambat.estimation.walk import leave_one_out_walk_rates, split_drift
from wambat.model.flight import rk4
from wambat.validate import non_negative, positive

__all__ = ["DEFAULT_PLAN_TIMES", "ChainFlight", "ChainPoint", "ChainSettings", "ChainSummary",
           "effective_settings", "predictive_prior", "prepare", "run_chain", "summarize"]

DEFAULT_PLAN_TIMES = (0.10, 0.15, 0.20)  # [s] after the first sample (issue 17)
RESIDUAL_CLIP = 0.01  # [m] own-fit residuals beyond this are tracking outliers, not template
NOISE_BIN = 0.02      # [s] time bins of the measurement-noise profile
MIN_VARIANCE = 1e-7   # [m²] floor of a bin's variance (0.3 mm): bins with few samples
MAD_TO_SIGMA = 1.4826  # σ = 1.4826 · median absolute deviation for normal data
BAND = 0.95           # the consistency bands of NIS and NEES
MIN_PRIOR_FLIGHTS = 8  # the launch prior's (6, 6) covariance from >= 7 other flights


@dataclass(frozen=True)
class ChainSettings:
    """How the chain is run; the defaults are the corrections measured on the flights."""

    plan_times: tuple[float, ...] = DEFAULT_PLAN_TIMES
    measurement_noise: float = PAPER_R    # R₀ [m²] (the calibration's starting value)
    calibrate_noise: bool = True          # R from the other flights' NIS (see above)
    residual_template: bool = True        # subtract the other flights' early residual
    process_noise: float = 0.0            # q [m²/s³]
    online_coefficients: bool = True      # e_d, k in the state, prior (e_d, k) ± class spread
    noise_profile: bool = True            # R(t) from the other flights' scatter per time bin
    launch_prior: float = 0.0             # > 0: the filter starts from the other flights'
    #   own-fit (p, v, e_d, k) at the first sample, mean and this × covariance (needs own
    #   coefficients and online coefficients); 0: the five-frame fit, P₀ = 100
    gate_chi2: float = DEFAULT_GATE_CHI2  # the EKF's NIS gate (χ²₂ at 1 − 10⁻⁴)
    launch_prior_coupled: bool = True     # False: the launch state's prior alone, and the
    #   coefficients' class prior (mean, σ) independent of it
    noise_per_coordinate: bool = False    # R(t) per coordinate (x along the track, y)
    noise_correlation: bool = True        # AR(1) noise in the EKF (`correlated`), τ_x, τ_y
    #   from the other flights' lag-one residual correlation
    coefficient_prior_scale: float = 1.0  # the online prior's σ × this
    coefficient_random_walk: float = 0.0  # c: e_d, k random walks of density c σ² per s
    predictive_prior: bool = False        # the online prior's σ × √((m + 1)/(m − 1)), m the
    #   other flights: the predictive spread of a new flight (`predictive_prior`)
    coefficient_walk_from_flights: bool = False  # e_d, k random walks at the rate derived from
    #   the other flights' split-flight fits (`wambat.estimation.walk`); replaces c
    huber_k: float = math.inf             # Huber weights in the update (EKFSettings.huber_k)

    def __post_init__(self):
        for t in self.plan_times:
            positive("plan time", t)
        positive("measurement_noise", self.measurement_noise)
        positive("gate_chi2", self.gate_chi2)
        non_negative("launch_prior", self.launch_prior)
        positive("coefficient_prior_scale", self.coefficient_prior_scale)
        non_negative("coefficient_random_walk", self.coefficient_random_walk)
        if not self.huber_k > 0.0:
            raise InputError(f"huber_k = {self.huber_k!r} must be > 0 (inf: off)")


@dataclass(frozen=True)
class ChainFlight:
    """One measured flight for the chain.

    t: (n,) times from the first sample [s]; z: (n, 2) positions in the flight's plane [m];
    e_d, k: class coefficients fitted on the other flights (k = e_m·ω); own: the flight's own
    whole-flight fit, t (m,) -> (p (m, 2), v (m, 2)).
    """

    name: str
    t: np.ndarray
    z: np.ndarray
    e_d: float
    k: float
    own: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
    e_d_sigma: float = math.nan   # spread of the other flights' own e_d (online prior σ)
    k_sigma: float = math.nan     # spread of the other flights' own k
    own_e_d: float = math.nan     # the flight's own whole-flight e_d, k: hindsight, used only by
    own_k: float = math.nan       # the known-coefficients diagnostic (never by the chain)


@dataclass(frozen=True)
class ChainPoint:
    """One flight at one plan time; errors in m, velocities in m/s."""

    t_plan: float
    t_estimate: float          # time of the last sample fed [s]
    lost: bool                 # no estimate at t_p (not initialized, or restarted)
    error_m: float
    ideal_error_m: float
    velocity_bias: float       # (v̂ - v_own)·u along the track
    velocity_sigma: float      # the filter's σ along the track
    nees: float                # 4-D, (p, v) against the whole-flight fit
    prediction_rms_m: float    # the filter's own √trace of the predicted position covariance
    prediction_nees: float     # 2-D, at the target: its predicted covariance + R
    nis_sum: float             # over the frames up to t_p
    nis_frames: int
    converged: bool
    gated: int
    resets: int
    measurement_noise: float   # R used [m²]


@dataclass(frozen=True)
class ChainSummary:
    """A class at one plan time: the keys of `validate-flights`' JSON `chain`."""

    t_plan: float
    flights: int
    median_error_m: float
    worst_error_m: float
    median_error_ideal_m: float
    worst_error_ideal_m: float
    mean_nis: float
    nis_band: tuple[float, float]   # 95 % band of the mean NIS over these frames
    mean_nees: float
    nees_band: tuple[float, float]  # 95 % band of the mean 4-D NEES over these flights
    velocity_bias_m_s: float        # mean along-track bias
    velocity_sigma_m_s: float       # mean filter σ along the track
    median_prediction_rms_m: float  # the filter's own expected error at the target (median)
    mean_prediction_nees: float     # 2-D at the target (2 when the prediction is consistent)
    prediction_nees_band: tuple[float, float]
    converged: int
    gated_frames: int
    lost_tracks: int
    measurement_noise_m2: float     # median R used
    # The same filter, samples and R(t) with the flight's own coefficients fixed (hindsight: a
    # diagnostic of the floor, not a chain a planner can run): the error left by the state
    # known from the samples up to t_p alone; nan when the flights carry no own coefficients.
    median_error_known_coefficients_m: float = math.nan
    worst_error_known_coefficients_m: float = math.nan
    median_prediction_rms_known_coefficients_m: float = math.nan  # its own √trace at the target
    # Per flight √(known-coefficients error² + ideal-state error²): the floor if the state
    # part (samples up to t_p) and the coefficient part (the class prior) were independent.
    median_error_floor_m: float = math.nan
    worst_error_floor_m: float = math.nan
    # The Cramér–Rao floor (`wambat.estimation.floor`): the best any estimator of the model can
    # do from the samples up to t_p with this R(t) and the class prior, plus the hindsight
    # fit's miss at the target; expected class median and worst, the fraction of draws that
    # meet the 6 / 15 mm target, and per flight its bound.
    median_error_crb_floor_m: float = math.nan
    worst_error_crb_floor_m: float = math.nan
    crb_floor_target_fraction: float = math.nan
    median_crb_rms_m: float = math.nan          # √tr C_T, median over flights
    median_model_error_m: float = math.nan      # |b|, median over flights
    crb_floor_flights: tuple[FloorPoint, ...] = ()


def predictive_prior(others: int) -> tuple[float, float]:
    """(ν, scale factor) of the predictive distribution of a new flight's coefficient from
    `others` = m flights' values under a normal class (mean and variance unknown, flat prior):
    Student's t with ν = m − 1 degrees of freedom, location their mean and scale s √(1 + 1/m),
    s their sd with ddof = 1; as a factor on their sd with ddof = 0 (`ChainFlight.e_d_sigma`,
    `k_sigma`), √(m/(m − 1)) √(1 + 1/m) = √((m + 1)/(m − 1)). m ≥ 3."""
    if others < 3:
        raise InputError(f"others = {others!r}: the predictive prior needs >= 3 other flights")
    return float(others - 1), math.sqrt((others + 1) / (others - 1))


def effective_settings(s: ChainSettings, flights: int) -> ChainSettings:
    """s with `predictive_prior` folded into coefficient_prior_scale (for a class of this many
    flights, each held out against the others)."""
    if not s.predictive_prior:
        return s
    return replace(s, predictive_prior=False, coefficient_prior_scale=(
        s.coefficient_prior_scale * predictive_prior(flights - 1)[1]))


def _residuals(f: ChainFlight) -> np.ndarray:
    p, _ = f.own(f.t)
    return np.clip(f.z - p, -RESIDUAL_CLIP, RESIDUAL_CLIP)


def _template(flights: Sequence[ChainFlight], j: int, res: list[np.ndarray]) -> np.ndarray:
    """(n, 2) median residual of the flights other than j at flight j's times (0 outside)."""
    t = flights[j].t
    others = [i for i in range(len(flights)) if i != j]
    out = np.zeros((t.size, 2))
    for c in range(2):
        vals = np.array([np.interp(t, flights[i].t, res[i][:, c], left=np.nan, right=np.nan)
                         for i in others]).reshape(len(others), t.size)
        seen = np.isfinite(vals).any(axis=0)   # times some other flight covers
        if seen.any():
            out[seen, c] = np.nanmedian(vals[:, seen], axis=0)
    return out


def _profile(flights: Sequence[ChainFlight], j: int, res: list[np.ndarray],
             per_coordinate: bool = False) -> np.ndarray:
    """Noise variance at flight j's times [m²]: in each NOISE_BIN-long bin of time since the
    first sample, the scatter of the other flights' own-fit residuals about their median
    there (the template's part removed), averaged over the two coordinates, (n,); or, with
    per_coordinate, per coordinate, (n, 2) columns x (along the track) and y."""
    t = flights[j].t
    edges = np.arange(0.0, max(float(f.t[-1]) for f in flights) + NOISE_BIN, NOISE_BIN)
    var = np.full((edges.size, 2), np.nan)
    pooled = [(flights[i].t, res[i]) for i in range(len(flights)) if i != j]
    for b, lo in enumerate(edges):
        vals = [r[(tt >= lo) & (tt < lo + NOISE_BIN)] for tt, r in pooled]
        vals = [v for v in vals if v.size]
        if vals:
            stack = np.concatenate(vals)
            if stack.shape[0] >= 2:  # robust: (1.4826 MAD)², outliers do not inflate it
                mad = np.median(np.abs(stack - np.median(stack, axis=0)), axis=0)
                v = (MAD_TO_SIGMA * mad) ** 2
                var[b] = v if per_coordinate else np.mean(v)
    var = np.maximum(var, MIN_VARIANCE)
    known = np.flatnonzero(np.isfinite(var[:, 0]))
    var = np.stack([np.interp(np.arange(edges.size), known, var[known, c]) for c in range(2)],
                   axis=1)  # empty bins: neighbours
    out = var[np.minimum((t / NOISE_BIN).astype(int), edges.size - 1)]
    return out if per_coordinate else out[:, 0]


def _estimator(f: ChainFlight, R: float, s: ChainSettings, prior: tuple | None = None,
               tau: tuple[float, float] = (0.0, 0.0),
               walk: tuple[float, float] | None = None) -> HybridEstimator:
    ekf = EKFSettings(e_d=f.e_d, e_m=f.k, measurement_noise=R, process_noise=s.process_noise,
                      gate_chi2=s.gate_chi2, noise_correlation_time=tau, huber_k=s.huber_k)
    if s.online_coefficients:
        c = s.coefficient_prior_scale
        sd, sk = positive("e_d_sigma", f.e_d_sigma), positive("k_sigma", f.k_sigma)
        q = walk if walk is not None else (s.coefficient_random_walk * sd ** 2,
                                           s.coefficient_random_walk * sk ** 2)
        ekf = replace(ekf, estimate_coefficients=True,
                      coefficient_prior=(f.e_d, c * sd, f.k, c * sk), initial_prior=prior,
                      coefficient_process_noise=q)
    return HybridEstimator(HybridSettings(ekf=ekf, track_spin=False, omega_default=1.0))


def _launch_priors(flights: Sequence[ChainFlight], scale: float,
                   coupled: bool = True) -> list[tuple]:
    """Per flight, the other flights' own-fit (p, v, e_d, k) at their first sample: mean
    (6,) and scale × covariance (6, 6), as the EKF's `initial_prior` (leave-one-out).
    coupled False: the (p, v) block alone, and (e_d, k) ~ the flight's class prior."""
    if len(flights) < MIN_PRIOR_FLIGHTS:
        raise InputError(f"launch_prior with {len(flights)} flights: a (6, 6) covariance from "
                         f"the other flights needs >= {MIN_PRIOR_FLIGHTS} flights")
    own = np.array([np.concatenate([*(x[0] for x in f.own(f.t[:1])), [f.own_e_d, f.own_k]])
                    for f in flights])
    out = []
    for j in range(len(flights)):
        others = np.delete(own, j, axis=0)
        mean, cov = others.mean(axis=0), scale * np.cov(others.T)
        if not coupled:
            f = flights[j]
            cov[4:, :], cov[:, 4:] = 0.0, 0.0
            cov[4, 4], cov[5, 5] = f.e_d_sigma ** 2, f.k_sigma ** 2
            mean[4:] = (f.e_d, f.k)
        out.append((tuple(mean), tuple(map(tuple, cov))))
    return out


def _chain_one(f: ChainFlight, z: np.ndarray, var: np.ndarray, s: ChainSettings,
               prior: tuple | None = None, tau: tuple[float, float] = (0.0, 0.0),
               walk: tuple[float, float] | None = None) -> list[ChainPoint]:
    R = float(np.median(var))
    est = _estimator(f, R, s, prior, tau, walk)
    rxy = var if var.ndim == 2 else np.stack([var, var], axis=1)  # (n, 2) [m²]
    t_target, target = float(f.t[-1]), f.z[-1]
    points, i, e = [], 0, None
    nis_sum, nis_n = 0.0, 0
    for t_p in sorted(s.plan_times):
        while i < f.t.size - 1 and f.t[i] <= t_p + 1e-9:   # never the target sample itself
            e = est.update(f.t[i], z[i], None, (float(rxy[i, 0]), float(rxy[i, 1])))
            if e.status is FrameStatus.UPDATED and math.isfinite(e.nis):  # gated: not counted
                nis_sum += e.nis
                nis_n += 1
            i += 1
        lost = e is None or not e.initialized or e.counters.resets > 0
        if e is None or not e.initialized:
            nan = math.nan
            points.append(ChainPoint(t_p, nan, True, nan, nan, nan, nan, nan, nan, nan, nis_sum,
                                     nis_n,
                                     False, 0 if e is None else e.counters.gated,
                                     0 if e is None else e.counters.resets, R))
            continue
        horizon = np.array([t_target - e.t])
        p_hat, _ = rk4(e.position, e.velocity, 1.0, e.e_d, e.e_m, horizon)  # coefficients in use
        p_own, v_own = (x[0] for x in f.own(np.array([e.t])))
        p_ideal, _ = rk4(p_own, v_own, 1.0, f.e_d, f.k, horizon)
        u = v_own / np.linalg.norm(v_own)
        d = np.concatenate([e.position - p_own, e.velocity - v_own])
        ahead = est.predict(t_target)  # the same RK4 of (35), with the covariance
        miss = p_hat[0] - target
        points.append(ChainPoint(
            t_p, e.t, lost, float(np.linalg.norm(p_hat[0] - target)),
            float(np.linalg.norm(p_ideal[0] - target)), float((e.velocity - v_own) @ u),
            float(math.sqrt(u @ e.covariance[2:, 2:] @ u)),
            float(d @ np.linalg.solve(e.covariance, d)),
            float(math.sqrt(np.trace(ahead.covariance[:2, :2]))),
            float(miss @ np.linalg.solve(ahead.covariance[:2, :2] + np.diag(rxy[-1]), miss)),
            nis_sum, nis_n,
            bool(e.converged),
            e.counters.gated, e.counters.resets, R))
    return points


def prepare(flights: Sequence[ChainFlight],
            s: ChainSettings) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """What the filter of each flight is fed: its samples with the other flights' residual
    template subtracted, z (n, 2) [m], and each sample's noise variance per coordinate (n,)
    [m²] (the other flights' R(t), scaled on their NIS) — both leave-one-out."""
    res = [_residuals(f) for f in flights]
    zs = [f.z - _template(flights, j, res) if s.residual_template else f.z
          for j, f in enumerate(flights)]
    var = [_profile(flights, j, res, s.noise_per_coordinate) if s.noise_profile
           else np.full(f.t.size, s.measurement_noise) for j, f in enumerate(flights)]
    if s.calibrate_noise:  # NIS ∝ 1/R (q = 0, diffuse P₀): R · mean NIS / 2, leave-one-out
        last = replace(s, plan_times=(max(s.plan_times),), launch_prior=0.0)
        pilot = [_chain_one(f, z, v, last)[-1] for f, z, v in zip(flights, zs, var, strict=True)]
        sums = np.array([p.nis_sum for p in pilot])
        counts = np.array([p.nis_frames for p in pilot])
        var = [v * float((sums.sum() - sums[j]) / (counts.sum() - counts[j])) / 2
               for j, v in enumerate(var)]
    return zs, var


def run_chain(flights: Sequence[ChainFlight],
              settings: ChainSettings | None = None) -> tuple[tuple[ChainSummary, ...],
                                                              tuple[tuple[ChainPoint, ...], ...]]:
    """The chain over one class's flights (≥ 2, leave-one-out): per plan time a summary, and
    per flight its points (flight order, plan times sorted)."""
    s = effective_settings(settings or ChainSettings(), len(flights))
    zs, var = prepare(flights, s)
    priors = (_launch_priors(flights, s.launch_prior, s.launch_prior_coupled)
              if s.launch_prior > 0.0
              else [None] * len(flights))
    taus = (leave_one_out_correlation_times([f.t for f in flights],
                                            [_residuals(f) for f in flights])
            if s.noise_correlation else [(0.0, 0.0)] * len(flights))
    walks: list[tuple[float, float] | None] = [None] * len(flights)
    if s.coefficient_walk_from_flights:   # the rate from the other flights' split fits
        walks = list(leave_one_out_walk_rates([split_drift(f.t, f.z, (f.e_d, f.k))
                                               for f in flights]))
    per_flight = tuple(tuple(_chain_one(f, z, v, s, pr, tau, w))
                       for f, z, v, pr, tau, w in zip(flights, zs, var, priors, taus, walks,
                                                      strict=True))
    return summarize_chain(flights, zs, var, s, taus, per_flight), per_flight


def summarize_chain(flights: Sequence[ChainFlight], zs: list[np.ndarray],
                    var: list[np.ndarray], s: ChainSettings, taus: list,
                    per_flight: Sequence[Sequence[ChainPoint]]) -> tuple[ChainSummary, ...]:
    """One `ChainSummary` per plan time of `s` from every flight's points (per_flight[i][k]:
    flight i at plan time k), with the hindsight-coefficient diagnostic and the Cramér–Rao
    floor when every flight has its own whole-flight coefficients."""
    summaries = tuple(summarize([pts[k] for pts in per_flight])
                      for k in range(len(s.plan_times)))
    if all(math.isfinite(f.own_e_d) and math.isfinite(f.own_k) for f in flights):
        known = _known_coefficients(flights, zs, var, s, taus)
        summaries = tuple(_with_crb_floor(_with_known(c, [pts[k] for pts in known],
                                                      [pts[k] for pts in per_flight]),
                                          flights, var, taus)
                          for k, c in enumerate(summaries))
    return summaries


def _with_crb_floor(c: ChainSummary, flights: Sequence[ChainFlight], var: list[np.ndarray],
                    taus: list[tuple[float, float]]) -> ChainSummary:
    """The summary with the Cramér–Rao floor at its plan time (needs the own fits), with the
    chain's noise model: R(t) and, if the chain uses it, the AR(1) correlation."""
    points = []
    for f, v, tau in zip(flights, var, taus, strict=True):
        p0, v0 = (x[0] for x in f.own(f.t[:1]))
        theta = np.array([*p0, *v0, f.own_e_d, f.own_k])
        points.append(bound(f.t, f.z, v, theta, (f.e_d_sigma, f.k_sigma), c.t_plan, f.name,
                            tau))
    fl = summarize_floor(points)
    return replace(c, median_error_crb_floor_m=fl.median_m, worst_error_crb_floor_m=fl.worst_m,
                   crb_floor_target_fraction=fl.target_fraction,
                   median_crb_rms_m=fl.median_crb_rms_m,
                   median_model_error_m=fl.median_model_error_m,
                   crb_floor_flights=tuple(points))


def _known_coefficients(flights: Sequence[ChainFlight], zs: list[np.ndarray],
                        var: list[np.ndarray], s: ChainSettings,
                        taus: list[tuple[float, float]]) -> list[list[ChainPoint]]:
    """The chain with each flight's own (hindsight) e_d, k fixed: the floor's state part."""
    fixed = replace(s, online_coefficients=False)
    return [_chain_one(replace(f, e_d=f.own_e_d, k=f.own_k), z, v, fixed, None, tau)
            for f, z, v, tau in zip(flights, zs, var, taus, strict=True)]


def _with_known(c: ChainSummary, points: list[ChainPoint],
                chain: list[ChainPoint]) -> ChainSummary:
    ok = [(p, q) for p, q in zip(points, chain, strict=True)
          if not (math.isnan(p.error_m) or math.isnan(q.ideal_error_m))]
    err = np.array([p.error_m for p, _ in ok])
    floor = np.hypot(err, [q.ideal_error_m for _, q in ok])
    return replace(c, median_error_known_coefficients_m=float(np.median(err)),
                   worst_error_known_coefficients_m=float(np.max(err)),
                   median_prediction_rms_known_coefficients_m=float(
                       np.median([p.prediction_rms_m for p, _ in ok])),
                   median_error_floor_m=float(np.median(floor)),
                   worst_error_floor_m=float(np.max(floor)))


def summarize(points: list[ChainPoint]) -> ChainSummary:
    """One plan time's summary over a class's points (one per flight)."""
    ok = [p for p in points if not math.isnan(p.error_m)]
    err = np.array([p.error_m for p in ok])
    ideal = np.array([p.ideal_error_m for p in ok])
    frames = sum(p.nis_frames for p in points)
    n = len(ok)
    return ChainSummary(
        t_plan=points[0].t_plan, flights=len(points),
        median_error_m=float(np.median(err)), worst_error_m=float(np.max(err)),
        median_error_ideal_m=float(np.median(ideal)), worst_error_ideal_m=float(np.max(ideal)),
        mean_nis=sum(p.nis_sum for p in points) / frames,
        nis_band=(float(chi2.ppf((1 - BAND) / 2, 2 * frames) / frames),
                  float(chi2.ppf((1 + BAND) / 2, 2 * frames) / frames)),
        mean_nees=float(np.mean([p.nees for p in ok])),
        nees_band=(float(chi2.ppf((1 - BAND) / 2, 4 * n) / n),
                   float(chi2.ppf((1 + BAND) / 2, 4 * n) / n)),
        velocity_bias_m_s=float(np.mean([p.velocity_bias for p in ok])),
        velocity_sigma_m_s=float(np.mean([p.velocity_sigma for p in ok])),
        median_prediction_rms_m=float(np.median([p.prediction_rms_m for p in ok])),
        mean_prediction_nees=float(np.mean([p.prediction_nees for p in ok])),
        prediction_nees_band=(float(chi2.ppf((1 - BAND) / 2, 2 * n) / n),
                              float(chi2.ppf((1 + BAND) / 2, 2 * n) / n)),
        converged=sum(p.converged for p in points), gated_frames=sum(p.gated for p in points),
        lost_tracks=sum(p.lost for p in points),
        measurement_noise_m2=float(np.median([p.measurement_noise for p in points])))
