"""The hybrid motion estimator of Section 3.2: EKF for (p, v), least squares for (θ_o, ω_o).

`HybridEstimator.update(t, position_or_None, angle_or_None)` is called once per camera frame
(Algorithm 1, lines 2-5) and returns an `Estimate`: position, velocity and their covariance
from the flight EKF (Appendix D), θ_o and ω_o with their σ from the quadratic fit of the
angles (`wambat.estimation.spin`), the counters of refused input, and the convergence test of
Algorithm 1 line 6. The fit's ω_o (at the middle of each inter-frame interval) is the EKF's
input in the Magnus term of eq. (89).

`predict(t_star)` gives (p, v, P, θ_o, ω_o) at a future batting time t* (lines 9-10): p, v
and P by integrating eqs. (88)-(91) from the current estimate in steps of at most
`EKFSettings.max_step` (the predictor's RK4 step, 0.05 s), with ω_o from the spin fit's
extrapolation along the way; θ_o, ω_o by extrapolating the fit. A t* before the estimate's
time or more than `max_horizon` after it is refused: the result's `status` says why and its
numbers are NaN (the real-time loop never raises and never integrates for long).

The spin's decay rate λ of ω̇_o = −λ ω_o (`Estimate.decay_rate`, ≥ 0, with its σ) is read off
the same fit's curvature against a weak prior N(0, `decay_prior_sigma`²)
(`wambat.estimation.spin.estimate_decay`); the planner extrapolates θ_o, ω_o to t* with it
(`wambat.model.flight.spin_decay`). It is 0 without a spin fit, for an untracked spin and
with `estimate_decay=False` (the paper's constant spin).
"""

from __future__ import annotations

import enum
import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from wambat.errors import StateError
from wambat.estimation.convergence import ConvergenceCriterion, ConvergenceReport
from wambat.estimation.ekf import EKFSettings, FilterCounters, FlightEKF, FrameStatus
from wambat.estimation.propagation import MAX_HORIZON, propagate
from wambat.estimation.spin import DECAY_PRIOR_SIGMA, FULL_TURN, SpinTracker
from wambat.prediction import get_predictor
from wambat.validate import finite, in_closed, positive, real_array

__all__ = ["Estimate", "HybridEstimator", "HybridSettings", "PredictedState", "PredictionStatus",
           "SpinCounters"]

DEFAULT_ANGLE_SIGMA = math.radians(1.5)  # detector's orientation noise (issue: below 2°) [rad]
DEFAULT_MAX_HORIZON = 1.0  # [s] longest prediction: the measured flights last < 1 s in all
_NAN2 = np.full(2, math.nan)


@dataclass(frozen=True)
class HybridSettings:
    """Parameters of the hybrid estimator."""

    ekf: EKFSettings = field(default_factory=EKFSettings)
    track_spin: bool = True                   # False for the ping-pong ball (Section 8)
    angle_sigma: float = DEFAULT_ANGLE_SIGMA  # σ_θ of a measured angle [rad]
    angle_period: float = FULL_TURN           # symmetry period of the measured angle [rad]
    angle_gate_sigma: float = 5.0             # angle outlier gate [σ]
    omega_default: float = 0.0                # ω_o used before / without a spin fit [rad/s]
    criterion: ConvergenceCriterion = field(default_factory=ConvergenceCriterion)
    max_horizon: float = DEFAULT_MAX_HORIZON  # predict(t*) refuses t* beyond t + this [s]
    estimate_decay: bool = True               # False: decay_rate 0 (constant spin, the paper)
    decay_prior_sigma: float = DECAY_PRIOR_SIGMA  # σ of the decay rate's prior N(0, σ²) [1/s]

    def __post_init__(self):
        in_closed("max_horizon", self.max_horizon, 1e-3, MAX_HORIZON)
        positive("angle_sigma", self.angle_sigma)
        positive("angle_period", self.angle_period)
        positive("angle_gate_sigma", self.angle_gate_sigma)
        positive("decay_prior_sigma", self.decay_prior_sigma)
        finite("omega_default", self.omega_default)

    @classmethod
    def from_config(cls, object_name: str, overrides=(), **changes) -> HybridSettings:
        """Settings for a configured object (Table 2 e_d, e_m) and camera (R): wambat.config.

        `changes` replace fields of the EKF settings (e.g. process_noise=...) or of these.
        """
        from wambat.config import load_camera, load_object

        obj = load_object(object_name, overrides=overrides)
        cam = load_camera(overrides=overrides)
        ekf_fields = set(EKFSettings.__dataclass_fields__)
        ekf = EKFSettings(e_d=obj.e_d, e_m=obj.e_m, measurement_noise=cam.measurement_noise,
                          **{k: v for k, v in changes.items() if k in ekf_fields})
        rest = {k: v for k, v in changes.items() if k not in ekf_fields}
        rest.setdefault("track_spin", obj.shape != "ball")
        return cls(ekf=ekf, **rest)


@dataclass
class SpinCounters:
    """What happened to the measured angles."""

    accepted: int = 0
    missing: int = 0            # frames without an angle
    rejected_nonfinite: int = 0
    gated: int = 0              # outliers refused by the spin fit's gate


@dataclass(frozen=True)
class Estimate:
    """The object's state after one frame (NaN entries before the EKF is initialized)."""

    t: float                        # [s]
    initialized: bool
    position: np.ndarray            # (2,) [m]
    velocity: np.ndarray            # (2,) [m/s]
    covariance: np.ndarray          # (4, 4) of (p, v) [m², m²/s, m²/s²]
    position_sigma: np.ndarray      # (2,) [m]
    velocity_sigma: np.ndarray      # (2,) [m/s]
    theta: float                    # θ_o(t) from the fit, continuous [rad]
    omega: float                    # ω_o(t) [rad/s]
    theta_sigma: float              # [rad]
    omega_sigma: float              # [rad/s]
    converged: bool                 # Algorithm 1 line 6
    convergence: ConvergenceReport
    status: FrameStatus
    nis: float                      # this frame's normalized innovation squared
    counters: FilterCounters
    spin_counters: SpinCounters
    e_d: float                      # coefficients in use (online estimates if enabled)
    e_m: float
    coefficient_sigma: tuple[float, float]  # σ of (e_d, e_m); nan when not estimated
    reason: str = ""                # why the frame was refused or the filter restarted
    decay_rate: float = 0.0         # λ ≥ 0 of ω̇_o = −λ ω_o [1/s] (0: constant spin)
    decay_rate_sigma: float = math.nan  # σ of λ's posterior [1/s]; nan when not estimated


class PredictionStatus(enum.Enum):
    """Whether `HybridEstimator.predict` could predict to the requested time."""

    OK = "ok"
    REFUSED_PAST = "refused_past"          # t* before the estimate's time
    REFUSED_HORIZON = "refused_horizon"    # t* further ahead than `max_horizon` (or not finite)


@dataclass(frozen=True)
class PredictedState:
    """State predicted at a future time t* (Algorithm 1, lines 9-10); NaN unless `ok`."""

    t: float
    position: np.ndarray     # (2,) [m]
    velocity: np.ndarray     # (2,) [m/s]
    covariance: np.ndarray   # (4, 4)
    theta: float             # [rad]
    omega: float             # [rad/s]
    theta_sigma: float
    omega_sigma: float
    status: PredictionStatus = PredictionStatus.OK
    reason: str = ""         # why it was refused ("" when ok)

    @property
    def ok(self) -> bool:
        return self.status is PredictionStatus.OK


class HybridEstimator:
    """Per-frame estimator for the planner (Section 3.2).

    in_view: optional predicate "the camera sees world position p (2,)" (see `FlightEKF`).
    """

    def __init__(self, settings: HybridSettings | None = None,
                 in_view: Callable[[np.ndarray], bool] | None = None):
        self.settings = settings or HybridSettings()
        s = self.settings
        self.ekf = FlightEKF(s.ekf, in_view=in_view)
        self.spin = SpinTracker(angle_sigma=s.angle_sigma, period=s.angle_period,
                                gate_sigma=s.angle_gate_sigma) if s.track_spin else None
        self.spin_counters = SpinCounters()
        self._nis: deque[float] = deque(maxlen=s.criterion.nis_window)
        self._t_prev: float | None = None

    def _omega_at(self, t: float) -> float:
        fit = None if self.spin is None else self.spin.fit
        return self.settings.omega_default if fit is None else fit.at(t)[1]

    def _add_angle(self, t: float, angle) -> None:
        c = self.spin_counters
        if self.spin is None:
            return
        if angle is None:
            c.missing += 1
        elif not math.isfinite(angle := float(real_array("angle", angle, shape=(), exact=True))):
            c.rejected_nonfinite += 1
        elif self.spin.add(t, float(angle)):
            c.accepted += 1
        else:
            c.gated = self.spin.n_rejected

    def update(self, t: float, measurement=None, angle=None,
               variance: float | tuple[float, float] | None = None) -> Estimate:
        """Process the frame taken at t [s].

        measurement: position (2,) [m] or None; angle: rotation angle [rad] or None;
        variance: the position's noise variance [m²], one for both coordinates or (r_x, r_y)
        (None: the settings' R).
        A time, measurement or angle that is not a real number of its shape (a string, a bool,
        a complex number) is a caller's bug and raises InputError; a NaN one is a bad frame,
        refused in the returned status.
        """
        t = float(real_array("t", t, shape=(), exact=True))
        if measurement is not None:  # checked before the angle changes any state
            measurement = real_array("measurement (world (x, y) [m])", measurement, shape=(2,),
                                     exact=True)
        if self.ekf.time_problem(t):          # a refused frame time brings no angle either
            omega = self.settings.omega_default
        else:
            self._add_angle(t, angle)
            omega = self._omega_at(t if self._t_prev is None else 0.5 * (self._t_prev + t))
        step = self.ekf.step(t, measurement, omega, variance)
        if step.status is not FrameStatus.REJECTED_TIME:
            self._t_prev = t
        if step.status is FrameStatus.RESET:
            self._nis.clear()
        if step.status is FrameStatus.UPDATED and math.isfinite(step.nis):
            self._nis.append(step.nis)
        return self._estimate(step.t, step.status, step.nis, step.reason)

    def _spin_at(self, t: float) -> tuple[float, float, float, float]:
        fit = None if self.spin is None else self.spin.fit
        if fit is None:
            w = self.settings.omega_default if self.spin is None else math.nan
            return math.nan, w, math.nan, math.nan
        return fit.at(t)

    def _estimate(self, t: float, status: FrameStatus, nis: float, reason: str) -> Estimate:
        x, P = self.ekf.x, self.ekf.P
        theta, omega, theta_sig, omega_sig = self._spin_at(t)
        spin_sigma = None if self.spin is None else omega_sig
        report = self.settings.criterion.check(
            P, self.ekf.n_updates_since_init, self._nis, spin_sigma,
            0 if self.spin is None else self.spin.n)
        e_d, e_m = self.ekf.coefficients()
        if x is None or P is None:
            pos = vel = _NAN2.copy()
            cov = np.full((4, 4), math.nan)
            coef_sig = (math.nan, math.nan)
        else:
            pos, vel, cov = x[:2], x[2:4], P[:4, :4]
            coef_sig = ((math.sqrt(P[4, 4]), math.sqrt(P[5, 5])) if x.shape[0] == 6
                        else (math.nan, math.nan))
        d = np.sqrt(np.diag(cov))
        decay = (self.spin.decay(self.settings.decay_prior_sigma)
                 if self.spin is not None and self.settings.estimate_decay else None)
        return Estimate(
            t=t, initialized=x is not None, position=pos, velocity=vel, covariance=cov,
            position_sigma=d[:2], velocity_sigma=d[2:4], theta=theta, omega=omega,
            theta_sigma=theta_sig, omega_sigma=omega_sig, converged=report.converged,
            convergence=report, status=status, nis=nis, counters=self.ekf.counters.copy(),
            spin_counters=replace(self.spin_counters), e_d=e_d, e_m=e_m,
            coefficient_sigma=coef_sig, reason=reason,
            decay_rate=0.0 if decay is None else decay.rate,
            decay_rate_sigma=math.nan if decay is None else decay.sigma)

    def predict(self, t_star: float, predictor: str | None = None) -> PredictedState:
        """(p, v, P, θ_o, ω_o) at t* ≥ the last frame's time (see the module docstring).

        predictor: None integrates (88)-(89) with the fit's ω_o(t) along the way; a name of
        `wambat.model.flight.PREDICTORS` ("closed_form" = the paper's (37)-(38) of Algorithm 1
        line 9, "rk4", "gravity") takes p, v from that predictor with ω_o held at its current
        value (P is still integrated). Raises StateError (a RuntimeError) before the EKF is
        initialized (check `Estimate.initialized`) and InputError for an unknown predictor.
        """
        chosen = None if predictor is None else get_predictor(predictor)
        t0 = self.ekf.t
        if t0 is None:
            raise StateError("the estimator is not initialized yet (first frames pending)")
        t_star = float(t_star)
        refusal = self._refusal(t0, t_star)
        if refusal is not None:
            nan2 = _NAN2.copy()
            return PredictedState(t=t_star, position=nan2, velocity=nan2.copy(),
                                  covariance=np.full((4, 4), math.nan), theta=math.nan,
                                  omega=math.nan, theta_sigma=math.nan, omega_sigma=math.nan,
                                  status=refusal[0], reason=refusal[1])
        s = self.settings.ekf
        e_d, e_m = self.ekf.coefficients()
        x, P = self.ekf.x, self.ekf.P
        assert x is not None and P is not None  # initialized (t0 is set)
        n = max(1, math.ceil((t_star - t0) / s.max_step - 1e-9))
        edges = np.linspace(t0, max(t_star, t0), n + 1)
        for a, b in zip(edges[:-1], edges[1:], strict=False):
            x, P = propagate(x, P, b - a, self._omega_at(0.5 * (a + b)), e_d, e_m,
                             s.process_noise, s.g, s.max_step)
        position, velocity = x[:2], x[2:4]
        if chosen is not None:
            x0 = self.ekf.x
            assert x0 is not None
            p, v = chosen.predict(x0[:2], x0[2:4], self._omega_at(t0), e_d, e_m,
                                  np.array([max(t_star - t0, 0.0)]), g=s.g)
            position, velocity = p[0], v[0]
        theta, omega, theta_sig, omega_sig = self._spin_at(t_star)
        return PredictedState(t=t_star, position=position, velocity=velocity, covariance=P[:4, :4],
                              theta=theta, omega=omega, theta_sigma=theta_sig,
                              omega_sigma=omega_sig)

    def _refusal(self, t0: float, t_star: float) -> tuple[PredictionStatus, str] | None:
        """Why t* [s] cannot be predicted from the estimate at t0 [s] (None when it can)."""
        limit = self.settings.max_horizon
        if t_star < t0:
            return (PredictionStatus.REFUSED_PAST,
                    f"t* = {t_star!r} s is before the estimate's time {t0!r} s")
        if not t_star - t0 <= limit:
            return (PredictionStatus.REFUSED_HORIZON,
                    f"t* = {t_star!r} s is {t_star - t0:.6g} s after the estimate's time "
                    f"{t0!r} s, beyond max_horizon = {limit} s")
        return None
