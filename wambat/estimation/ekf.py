"""The EKF for the object's position and velocity during its incoming flight (Appendix D).

Built on `filterpy.kalman.ExtendedKalmanFilter`, whose own `predict()` is linear in F: the
prior is obtained here by integrating the state and its covariance over the (possibly
irregular) interval between frames (`propagation.propagate`, Appendix D 2(a)), and
filterpy's `update(z, HJacobian, Hx)` then corrects it with the measured position, eq. (90):
y = H x + ε, H = (U₂, 0), R = diag(1.11e-5, 1.11e-5) m².

Initialisation (Appendix D step 1, "an average of noisy measurements from the first five
frames"): the first five valid positions are fitted by least squares with the gravity-only
motion p(t) = p₁ + v₁ (t - t₁) - ½ g (t - t₁)² ŷ (drag changes that by < 1 mm over five
frames); x₀ = (p₁, v₁) at the first frame's time t₁, P₀ = diag(100, 100, 100, 100), and the
five frames are then filtered in order, so that no measurement is lost.

Bad input never reaches the filter: a non-finite or out-of-field position is refused and
counted; a position whose normalized innovation squared exceeds the χ² gate is refused and
counted; no position means a prediction-only step. After `max_consecutive_gated` refused
positions in a row the filter restarts from scratch (counted in `resets`).

Frame times: a frame not after the last accepted one (out of order), non-finite, or more than
`max_frame_gap` after it (implausibly far ahead, e.g. a stamp in ms among stamps in s) is
rejected (`REJECTED_TIME`, the step's `reason` says which) without touching the state, so the
next good frame goes on from the last accepted one and no propagation is ever longer than
`max_frame_gap`. Should `resync_frames` rejected frames in a row be in order among themselves,
each within `max_frame_gap` of the one before (a clock that really jumped, or a new track after
a long gap), the filter restarts on them (`RESET`): it can never stay stuck rejecting.

With `estimate_coefficients=True` the state is augmented with (e_d, e_m) (constant, prior
`coefficient_prior` = (mean, σ) each) to estimate them online (Section 9.1).
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from filterpy.kalman import ExtendedKalmanFilter

from wambat.errors import InputError, StateError
from wambat.estimation.correlated import PreviousSample, differenced
from wambat.estimation.propagation import DEFAULT_MAX_STEP, propagate
from wambat.model.flight import GRAVITY
from wambat.validate import finite, non_negative, positive, real_array

__all__ = [
    "DEFAULT_GATE_CHI2",
    "EKFSettings",
    "FilterCounters",
    "FilterStep",
    "FlightEKF",
    "FrameStatus",
    "initial_state",
]

DEFAULT_GATE_CHI2 = 18.42  # χ²(2 dof) quantile at 1 - 1e-4: about 1 good frame in 10⁴ refused
PAPER_R = 1.11e-5          # measurement noise variance per coordinate [m²], Appendix D
PAPER_P0 = 100.0           # initial variance of every state variable, Appendix D step 1
INIT_FRAMES = 5            # frames averaged for the initial state, Appendix D step 1
INIT_OUTLIER_SIGMA = 6.0   # an initial-fit residual beyond this many σ drops that frame
MAX_FRAME_GAP = 0.5        # [s] a frame later than this after the last one is refused: the
#                            whole flights last < 1 s and a 0.5 s gap is 70-90 lost frames
RESYNC_FRAMES = 3          # this many time-refused frames in a row, in order, restart the filter
_Var = float | tuple[float, float] | None  # a measurement's variance [m²]: both, or (r_x, r_y)


class FrameStatus(enum.Enum):
    """What the filter did with one frame."""

    INITIALIZING = "initializing"        # measurement buffered for the initial state
    UPDATED = "updated"                  # predicted and corrected by the measurement
    PREDICTED = "predicted"              # no measurement: prediction only
    GATED = "gated"                      # measurement refused by the χ² gate; prediction only
    REJECTED_NONFINITE = "rejected_nonfinite"  # NaN / inf measurement; prediction only
    REJECTED_OUTSIDE = "rejected_outside"      # outside the camera's field; prediction only
    REJECTED_TIME = "rejected_time"      # frame time out of order, not finite or too far ahead
    RESET = "reset"                      # too many gated in a row: restarted from this frame


@dataclass
class FilterCounters:
    """How many frames ended in each way since the filter was created (never reset)."""

    frames: int = 0
    updates: int = 0
    predictions_only: int = 0   # frames without a measurement
    gated: int = 0
    rejected_nonfinite: int = 0
    rejected_outside: int = 0
    rejected_time: int = 0
    resets: int = 0

    def copy(self) -> FilterCounters:
        return replace(self)


@dataclass(frozen=True)
class EKFSettings:
    """Parameters of the flight EKF (defaults: the paper's Appendix D and Table 2 dumbbell)."""

    e_d: float = 0.0738                   # drag constant of eq. (35) [1/m]
    e_m: float = 0.0016                   # lift constant of eq. (35)
    measurement_noise: float = PAPER_R    # R per coordinate [m²]
    initial_variance: float = PAPER_P0    # P₀ diagonal [m², (m/s)²]
    process_noise: float = 0.0            # q: white-noise acceleration density [m²/s³]; 0 = paper
    gate_chi2: float = DEFAULT_GATE_CHI2  # NIS threshold of the gate (inf: no gating)
    max_consecutive_gated: int = 6        # this many refused in a row restarts the filter
    init_frames: int = INIT_FRAMES
    max_step: float = DEFAULT_MAX_STEP    # RK4 step bound [s]
    max_frame_gap: float = MAX_FRAME_GAP  # a frame further ahead than this is refused [s]
    resync_frames: int = RESYNC_FRAMES    # time-refused frames in a row that restart the filter
    field: tuple[float, float, float, float] | None = None  # (x_min, x_max, y_min, y_max) [m]
    estimate_coefficients: bool = False   # augment the state with (e_d, e_m), Section 9.1
    coefficient_prior: tuple[float, float, float, float] = (0.05, 0.05, 0.0, 0.005)
    # (e_d mean, e_d σ, e_m mean, e_m σ) of the augmented state's prior
    g: float = GRAVITY                    # [m/s²]
    initial_prior: tuple[tuple[float, ...], tuple[tuple[float, ...], ...]] | None = None
    # (mean (dim_x,), covariance (dim_x, dim_x)) of the state at the first valid frame, in
    # place of the five-frame fit and P₀ (e.g. a launcher's spread of launch states and
    # coefficients learned from other flights); None: Appendix D step 1
    noise_correlation_time: tuple[float, float] = (0.0, 0.0)
    # (τ_x, τ_y) [s] of AR(1) time-correlated position noise (`correlated`); 0: white
    coefficient_process_noise: tuple[float, float] = (0.0, 0.0)
    # random-walk densities of (e_d, e_m) in the augmented state [1/(m² s), 1/s]; 0: constant
    huber_k: float = math.inf
    # a position whose NIS exceeds k² gets its variance × √NIS / k (Huber weights); inf: off

    def __post_init__(self):
        non_negative("e_d", self.e_d)
        finite("e_m", self.e_m)
        positive("measurement_noise", self.measurement_noise)
        positive("initial_variance", self.initial_variance)
        non_negative("process_noise", self.process_noise)
        positive("gate_chi2", self.gate_chi2)
        positive("max_consecutive_gated", self.max_consecutive_gated)
        if int(self.init_frames) < 2:
            raise InputError(f"init_frames = {self.init_frames!r} must be >= 2")
        positive("max_step", self.max_step)
        positive("max_frame_gap", self.max_frame_gap)
        if int(self.resync_frames) < 1:
            raise InputError(f"resync_frames = {self.resync_frames!r} must be >= 1")
        if self.field is not None:
            x0, x1, y0, y1 = (finite("field", f) for f in self.field)
            if not (x0 < x1 and y0 < y1):
                    raise InputError(f"field = {self.field!r} must be (x_min, x_max, y_min, y_max)"
                                 " with min < max")
        for i, name in enumerate(("e_d prior mean", "e_d prior sigma", "e_m prior mean",
                                  "e_m prior sigma")):
            (positive if i % 2 else finite)(f"coefficient_prior {name}", self.coefficient_prior[i])
        if self.initial_prior is not None:
            _check_prior(self.initial_prior, self.dim_x)
        if len(self.noise_correlation_time) != 2:
            raise InputError(f"noise_correlation_time = {self.noise_correlation_time!r} must be "
                             "(tau_x, tau_y) [s]")
        for tc in self.noise_correlation_time:
            non_negative("noise_correlation_time", tc)
        for qc in self.coefficient_process_noise:
            non_negative("coefficient_process_noise", qc)
        if not self.huber_k > 0.0:
            raise InputError(f"huber_k = {self.huber_k!r} must be > 0 (inf: off)")

    @property
    def dim_x(self) -> int:
        return 6 if self.estimate_coefficients else 4


def _check_prior(prior, n: int) -> None:
    """An initial prior must be a finite mean (n,) and a symmetric positive definite (n, n)."""
    try:
        mean, cov = (np.array(a, dtype=float) for a in prior)
    except (TypeError, ValueError) as exc:
        raise InputError(f"initial_prior = {prior!r} must be (mean, covariance): {exc}") from None
    if mean.shape != (n,) or cov.shape != (n, n) or not (np.all(np.isfinite(mean))
                                                         and np.all(np.isfinite(cov))):
        raise InputError(f"initial_prior has mean {mean.shape} and covariance {cov.shape}: "
                         f"expected finite ({n},) and ({n}, {n})")
    if not np.allclose(cov, cov.T) or np.linalg.eigvalsh(cov).min() <= 0.0:
        raise InputError(f"initial_prior covariance = {cov.tolist()} is not symmetric "
                         "positive definite")


@dataclass(frozen=True)
class FilterStep:
    """The filter after one frame: state at time t (None while initializing).

    t is the frame's time, except for a REJECTED_TIME frame: then the unchanged state's time.
    """

    t: float
    status: FrameStatus
    x: np.ndarray | None          # (4,) p, v [m, m/s] or (6,) with e_d, e_m
    P: np.ndarray | None          # (n, n)
    nis: float                    # normalized innovation squared of this frame (nan if none)
    counters: FilterCounters
    reason: str = ""              # why the frame was refused or the filter restarted ("" if not)


def initial_state(t: np.ndarray, z: np.ndarray,
                  g: float = GRAVITY) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares (p₁, v₁) at t[0] from positions z (n, 2) at times t (n,), gravity known.

    Fits p(t) = p₁ + v₁ τ - ½ g τ² ŷ, τ = t - t[0]. Returns x₀ (4,) and the residuals (n, 2).
    """
    tau = t - t[0]
    a = np.stack([np.ones_like(tau), tau], axis=1)        # (n, 2)
    target = z + np.stack([np.zeros_like(tau), 0.5 * g * tau * tau], axis=1)
    coef, *_ = np.linalg.lstsq(a, target, rcond=None)      # (2, 2): rows p₁, v₁
    return np.concatenate([coef[0], coef[1]]), target - a @ coef


def _variance(variance) -> float | tuple[float, float]:
    """A measurement's variance [m²]: a positive number, or (r_x, r_y) positive numbers."""
    if np.ndim(variance) == 0:
        return positive("variance", variance)
    v = real_array("variance (r_x, r_y) [m²]", variance, shape=(2,), exact=True)
    return positive("variance r_x", float(v[0])), positive("variance r_y", float(v[1]))


def _h_jacobian(x: np.ndarray) -> np.ndarray:
    H = np.zeros((2, x.shape[0]))
    H[0, 0] = H[1, 1] = 1.0                                # H = (U₂, 0), eq. (90)
    return H


def _hx(x: np.ndarray) -> np.ndarray:
    return x[:2]


class FlightEKF:
    """Online EKF of Appendix D: `step(t, z, omega)` once per camera frame.

    in_view: optional predicate on a world position (2,) [m], False when the camera cannot see
    it (e.g. `lambda p: bool(cam.in_image(cam.project(p)))` with `wambat.perception.Camera`); such
    positions are refused like those outside `settings.field`.
    """

    def __init__(self, settings: EKFSettings | None = None,
                 in_view: Callable[[np.ndarray], bool] | None = None):
        self.settings = settings or EKFSettings()
        self.in_view = in_view
        self.counters = FilterCounters()
        self._restart()

    def _restart(self) -> None:
        s = self.settings
        self._ekf = ExtendedKalmanFilter(dim_x=s.dim_x, dim_z=2)
        self._ekf.R = np.eye(2) * s.measurement_noise
        self._t: float | None = None          # time of the current estimate
        self._buffer: list[tuple[float, np.ndarray, float, _Var]] = []  # (t, z, ω, r)
        self._last_t: float | None = None      # time of the last accepted frame
        self._n_gated_row = 0
        self._time_refused: list[tuple[float, np.ndarray | None, float]] = []  # in a row
        self.n_updates_since_init = 0
        self._prev: PreviousSample | None = None  # last sample used (correlated noise)
        self._omega = 0.0                          # ω of the last propagation [rad/s]

    # ----------------------------------------------------------------- state access
    @property
    def initialized(self) -> bool:
        return self._t is not None

    @property
    def t(self) -> float | None:
        return self._t

    @property
    def x(self) -> np.ndarray | None:
        return None if self._t is None else self._ekf.x.copy()

    @property
    def P(self) -> np.ndarray | None:
        return None if self._t is None else self._ekf.P.copy()

    def coefficients(self) -> tuple[float, float]:
        """(e_d, e_m) in use: the augmented state's estimate, else the settings' constants."""
        if self.settings.estimate_coefficients and self._t is not None:
            return float(self._ekf.x[4]), float(self._ekf.x[5])
        return self.settings.e_d, self.settings.e_m

    # ----------------------------------------------------------------- filtering
    def _propagate_to(self, t: float, omega: float) -> None:
        s = self.settings
        e_d, e_m = self.coefficients()
        assert self._t is not None  # called on an initialized filter only
        x, P = propagate(self._ekf.x, self._ekf.P, t - self._t, omega, e_d, e_m,
                         s.process_noise, s.g, s.max_step)
        if s.estimate_coefficients and max(s.coefficient_process_noise) > 0.0:
            P[4, 4] += (t - self._t) * s.coefficient_process_noise[0]   # random walk
            P[5, 5] += (t - self._t) * s.coefficient_process_noise[1]
        self._ekf.x, self._ekf.P = x, P
        self._ekf.x_prior, self._ekf.P_prior = x.copy(), P.copy()
        self._t = t
        self._omega = omega

    def _correct(self, z: np.ndarray, gate: bool,
                 r: _Var = None) -> tuple[bool, float]:
        """Gate z on its NIS, then filterpy's EKF update; returns (accepted, NIS).

        r: this measurement's variance [m²], one for both coordinates or (r_x, r_y) (None:
        the settings' R); R = diag(r_x, r_y).
        """
        P = self._ekf.P
        if r is None:
            r = self.settings.measurement_noise
        rx, ry = (r, r) if isinstance(r, float) else r
        tau = self.settings.noise_correlation_time
        if self._prev is not None and max(tau) > 0.0:   # AR(1) noise: the differenced sample
            assert self._t is not None
            e_d, e_m = self.coefficients()
            zd, hd, H, R = differenced(self._ekf.x, self._t, z, (rx, ry), self._prev, tau,
                                       self._omega, e_d, e_m, self.settings.g)
            y = zd - hd
            S = H @ P @ H.T + R
            nis = float(y @ np.linalg.solve(S, y))
            if gate and not nis <= self.settings.gate_chi2:
                return False, nis
            self._ekf.update(zd, lambda _x: H, lambda _x: hd, R=R * self._huber(nis))
        else:
            y = z - self._ekf.x[:2]
            a, b, d = P[0, 0] + rx, P[0, 1], P[1, 1] + ry     # S = H P Hᵀ + R (2 × 2)
            nis = float((d * y[0] * y[0] - 2.0 * b * y[0] * y[1] + a * y[1] * y[1])
                        / (a * d - b * b))
            if gate and not nis <= self.settings.gate_chi2:
                return False, nis
            self._ekf.update(z, _h_jacobian, _hx, R=np.diag([rx, ry]) * self._huber(nis))
        self._ekf.P = 0.5 * (self._ekf.P + self._ekf.P.T)
        assert self._t is not None
        self._prev = PreviousSample(self._t, z.copy(), (float(rx), float(ry)))
        return True, nis

    def _huber(self, nis: float) -> float:
        """The variance factor of a measurement with this NIS: √NIS / k above k², else 1."""
        k = self.settings.huber_k
        return math.sqrt(nis) / k if nis > k * k else 1.0

    def _initialize(self) -> None:
        s = self.settings
        ts = np.array([b[0] for b in self._buffer])
        zs = np.array([b[1] for b in self._buffer])
        x0, res = initial_state(ts, zs, s.g)
        worst = int(np.argmax(np.max(np.abs(res), axis=1)))
        if np.max(np.abs(res[worst])) > INIT_OUTLIER_SIGMA * math.sqrt(s.measurement_noise):
            del self._buffer[worst]             # an outlier among the first frames: wait
            return
        if s.initial_prior is not None:
            x0, P0 = (np.array(a, dtype=float) for a in s.initial_prior)
        elif s.estimate_coefficients:
            ed, ed_sig, em, em_sig = s.coefficient_prior
            x0 = np.concatenate([x0, [ed, em]])
            P0 = np.diag([s.initial_variance] * 4 + [ed_sig ** 2, em_sig ** 2])
        else:
            P0 = np.eye(4) * s.initial_variance
        self._ekf.x, self._ekf.P = x0, P0
        self._t = float(ts[0])
        for t_i, z_i, w_i, r_i in self._buffer:     # filter the initial frames themselves
            self._propagate_to(t_i, w_i)
            self._correct(z_i, gate=False, r=r_i)
            self.n_updates_since_init += 1
        self._buffer = []

    def _inside(self, z: np.ndarray) -> bool:
        f = self.settings.field
        if f is not None and not (f[0] <= z[0] <= f[1] and f[2] <= z[1] <= f[3]):
            return False
        if self.in_view is None:
            return True
        try:
            return bool(self.in_view(z))
        except ValueError:  # includes InputError: a position the camera model cannot map
            return False

    def step(self, t: float, z: np.ndarray | None, omega: float = 0.0,
             variance: float | tuple[float, float] | None = None) -> FilterStep:
        """Process the frame taken at time t [s] with measured position z (2,) [m] or None.

        omega: the object's angular velocity over the interval ending at t [rad/s] (the
        EKF's input, from the spin fit). variance: this measurement's noise variance [m²],
        one for both coordinates or (r_x, r_y) (a tracker's own figure or a calibrated noise
        model; None: the settings' R). Never raises on bad measured values (NaN, out of view,
        outliers, stale times): the returned status says what happened. A z of the wrong
        shape or a variance that is not a positive finite number (or two) is a caller's bug
        and raises InputError.
        """
        r = None if variance is None else _variance(variance)
        if z is not None:
            # a caller's bug (not a bad frame): strings, bools, complex or another shape raise
            z = real_array("measurement (world (x, y) [m])", z, shape=(2,), exact=True)
        c = self.counters
        c.frames += 1
        t = float(t)
        why = self.time_problem(t)
        if why:
            c.rejected_time += 1
            if self._resync(t, z, float(omega)):
                c.resets += 1
                return self._result(t, FrameStatus.RESET, math.nan,
                                    f"{why}; {self.settings.resync_frames} such frames in a row "
                                    "form a consistent clock: the filter restarts on them")
            t_state = t if self._t is None else self._t   # the state stays where it was
            return self._result(t_state, FrameStatus.REJECTED_TIME, math.nan, why)
        self._time_refused = []
        self._last_t = t
        status = None
        if z is None:
            c.predictions_only += 1
            status = FrameStatus.PREDICTED
        else:
            if not np.all(np.isfinite(z)):
                c.rejected_nonfinite += 1
                status = FrameStatus.REJECTED_NONFINITE
            elif not self._inside(z):
                c.rejected_outside += 1
                status = FrameStatus.REJECTED_OUTSIDE
        if not self.initialized:
            if status is None:
                assert z is not None  # status is set for every frame without a position
                self._buffer.append((t, z, float(omega), r))
                if len(self._buffer) >= self.settings.init_frames:
                    self._initialize()
                if self.initialized:
                    c.updates += self.settings.init_frames
                    return self._result(t, FrameStatus.UPDATED, math.nan)
                return self._result(t, FrameStatus.INITIALIZING, math.nan)
            return self._result(t, status, math.nan)
        self._propagate_to(t, float(omega))
        if status is not None:
            return self._result(t, status, math.nan)
        assert z is not None
        accepted, nis = self._correct(z, gate=True, r=r)
        if accepted:
            self._n_gated_row = 0
            c.updates += 1
            self.n_updates_since_init += 1
            return self._result(t, FrameStatus.UPDATED, nis)
        c.gated += 1
        self._n_gated_row += 1
        if self._n_gated_row >= self.settings.max_consecutive_gated:
            c.resets += 1
            self._restart()
            self._last_t = t
            self._buffer.append((t, z, float(omega), r))
            return self._result(t, FrameStatus.RESET, nis,
                                f"{self.settings.max_consecutive_gated} measurements in a row "
                                "refused by the gate: the filter restarts on this one")
        return self._result(t, FrameStatus.GATED, nis)

    def time_problem(self, t: float) -> str:
        """Why frame time t [s] cannot follow the last accepted frame ("" when it can)."""
        last = self._last_t
        if not math.isfinite(t):
            return f"frame time t = {t!r} is not finite"
        if last is None:
            return ""
        if t <= last:
            return f"frame time t = {t!r} s is not after the last accepted frame's {last!r} s"
        if t - last > self.settings.max_frame_gap:
            return (f"frame time t = {t!r} s is {t - last:.6g} s after the last accepted frame "
                    f"({last!r} s), more than max_frame_gap = {self.settings.max_frame_gap} s")
        return ""

    def _resync(self, t: float, z, omega: float) -> bool:
        """Record a time-refused frame; True when the filter restarted on the recent ones."""
        if not math.isfinite(t):
            return False
        run = self._time_refused
        if run and not (0.0 < t - run[-1][0] <= self.settings.max_frame_gap):
            run.clear()
        run.append((t, z, omega))
        if len(run) < self.settings.resync_frames:
            return False
        frames = list(run)
        self._restart()
        for t_i, z_i, w_i in frames:             # the consistent frames start the new track
            self._last_t = t_i
            if z_i is None:
                continue
            if np.all(np.isfinite(z_i)) and self._inside(z_i):
                self._buffer.append((t_i, z_i, w_i, None))
        return True

    def _result(self, t: float, status: FrameStatus, nis: float, reason: str = "") -> FilterStep:
        return FilterStep(t=t, status=status, x=self.x, P=self.P, nis=nis,
                          counters=self.counters.copy(), reason=reason)

    def predict(self, t: float, omega: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """(x, P) propagated from the current estimate to time t [s], without changing it.

        self.t ≤ t ≤ self.t + MAX_HORIZON, else InputError naming t (`propagate`'s bound).
        """
        if self._t is None:
            raise StateError("the filter is not initialized yet")
        t = finite("t", t)
        if t < self._t:
            raise InputError(f"t = {t!r} s is before the estimate's time {self._t!r} s")
        s = self.settings
        e_d, e_m = self.coefficients()
        return propagate(self._ekf.x, self._ekf.P, t - self._t, omega, e_d, e_m,
                         s.process_noise, s.g, s.max_step)

