"""Rotation and angular velocity of the flying object by quadratic least squares (Section 3.2).

The paper estimates the object's rotation angle θ_o by fitting a quadratic in time to the
angles measured in the frames so far; the fit's derivative approximates ω_o(t), and both are
extrapolated to the batting time t* (Algorithm 1, line 10; Fig. 5(a)). This module holds

- `unwrap_angles` / `unwrap_to`: angles measured modulo the object's symmetry period made
  continuous (2π for the dumbbell with its orange marker and the square with its "T" of
  tapes, Section 8; π or π/2 for the bare shapes);
- `fit_spin`: the batch quadratic least-squares fit with its covariance (a `SpinFit`);
- `SpinTracker`: the online version, fed one angle per frame, unwrapping each new angle
  against the current fit's prediction (robust to missed frames) and gating outliers;
- `estimate_decay`: the spin's decay rate λ of ω̇_o = −λ ω_o read off a fit's curvature, with
  a weak prior (`DecayEstimate`; `SpinTracker.decay` for the online fit);
- `constant_rate_filter`: the paper's rejected alternative, a Kalman filter on (θ_o, ω_o) with
  dθ/dt = ω, dω/dt = 0 (Section 3.2, "the second EKF" of Fig. 5(a)), for comparison.

Angles in rad (counter-clockwise about the normal of Π), times in s, ω in rad/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wambat.errors import InputError
from wambat.validate import finite_array, positive

__all__ = [
    "DECAY_PRIOR_SIGMA",
    "FULL_TURN",
    "DecayEstimate",
    "SpinFit",
    "SpinExtrapolation",
    "SpinTracker",
    "constant_rate_filter",
    "estimate_decay",
    "fit_spin",
    "unwrap_angles",
    "unwrap_to",
]

FULL_TURN = 2.0 * math.pi  # period of an angle with a full orientation marker [rad]
_N_COEF = 3  # θ(t) = c0 + c1 τ + c2 τ², τ = t - t_ref
MIN_FRAMES = _N_COEF  # fewest angles that determine the quadratic
# σ of the decay rate's prior N(0, σ²) [1/s]: one σ is a spin that falls by e in 1 s, two σ
# halves it in 0.35 s, within one flight; the air's damping of a 0.1 m-radius body spinning
# at ~10 rad/s is of order e_d r ω ≈ 0.1 1/s (Table 2's e_d), so the prior holds "no decay"
# and decays an order of magnitude faster than that (docs/estimation.md, "spin decay").
DECAY_PRIOR_SIGMA = 1.0


def unwrap_angles(theta: np.ndarray, period: float = FULL_TURN) -> np.ndarray:
    """Make a sequence of angles known modulo `period` continuous along the last axis.

    theta: (..., n) [rad]; consecutive samples must differ (in truth) by less than
    period / 2. An object symmetric under a rotation by 2π/k has period 2π/k.
    Returns (..., n) [rad] with theta[..., 0] unchanged.
    """
    return np.unwrap(np.asarray(theta, dtype=float), period=period, axis=-1)


def unwrap_to(angle, reference, period: float = FULL_TURN):
    """The representative of `angle` (mod `period`) closest to `reference`. Broadcasts. [rad]"""
    angle = np.asarray(angle, dtype=float)
    return angle + period * np.round((np.asarray(reference, dtype=float) - angle) / period)


@dataclass(frozen=True)
class SpinExtrapolation:
    """Rotation angle and angular velocity predicted by a fit at times t (any shape)."""

    t: np.ndarray             # [s]
    theta: np.ndarray         # θ_o(t) [rad], continuous (unwrapped)
    omega: np.ndarray         # ω_o(t) = dθ_o/dt [rad/s]
    theta_sigma: np.ndarray   # standard deviation of θ_o(t) from the fit's covariance [rad]
    omega_sigma: np.ndarray   # standard deviation of ω_o(t) [rad/s]


@dataclass(frozen=True)
class SpinFit:
    """θ(t) ≈ c0 + c1 (t - t_ref) + c2 (t - t_ref)², the quadratic fit of Section 3.2.

    `covariance` is that of (c0, c1, c2): σ² (AᵀA)⁻¹ with σ the given angle noise, or the
    residual standard deviation when none was given (needs more than three angles).
    """

    t_ref: float                 # [s]
    coefficients: np.ndarray     # (3,) [rad, rad/s, rad/s²]
    covariance: np.ndarray       # (3, 3)
    n: int                       # number of angles fitted
    residual_rms: float          # [rad]

    def at(self, t: float) -> tuple[float, float, float, float]:
        """(θ_o, ω_o, σ_θ, σ_ω) at one time t [s]: `predict` for a scalar, as floats (fast)."""
        tau = float(t) - self.t_ref
        c, C = self.coefficients, self.covariance
        theta = c[0] + tau * (c[1] + tau * c[2])
        omega = c[1] + 2.0 * tau * c[2]
        g = (1.0, tau, tau * tau)
        var_theta = sum(g[i] * C[i, j] * g[j] for i in range(3) for j in range(3))
        var_omega = C[1, 1] + 4.0 * tau * C[1, 2] + 4.0 * tau * tau * C[2, 2]
        return (float(theta), float(omega), math.sqrt(max(var_theta, 0.0)),
                math.sqrt(max(var_omega, 0.0)))

    def predict(self, t) -> SpinExtrapolation:
        """θ_o, ω_o and their σ at times t (any shape) by evaluating / differentiating the fit."""
        t = np.asarray(t, dtype=float)
        tau = t - self.t_ref
        one, zero = np.ones_like(tau), np.zeros_like(tau)
        g_theta = np.stack([one, tau, tau * tau], axis=-1)      # ∂θ/∂c
        g_omega = np.stack([zero, one, 2.0 * tau], axis=-1)     # ∂ω/∂c
        c, cov = self.coefficients, self.covariance
        return SpinExtrapolation(
            t=t,
            theta=g_theta @ c,
            omega=g_omega @ c,
            theta_sigma=np.sqrt(np.einsum("...i,ij,...j->...", g_theta, cov, g_theta)),
            omega_sigma=np.sqrt(np.einsum("...i,ij,...j->...", g_omega, cov, g_omega)),
        )


def _solve_normal(ata: np.ndarray, atb: np.ndarray, btb: float, n: int,
                  sigma: float | None, t_ref: float) -> SpinFit | None:
    """The fit from the normal equations; None when they are singular (repeated times)."""
    try:
        inv = np.linalg.inv(ata)
    except np.linalg.LinAlgError:
        return None
    scale = float(np.prod(np.diag(ata)))
    if not np.all(np.isfinite(inv)) or abs(np.linalg.det(ata)) <= 1e-14 * scale:
        return None
    c = inv @ atb
    sse = max(btb - 2.0 * c @ atb + c @ ata @ c, 0.0)  # Σ residual²
    rms = math.sqrt(sse / n)
    if sigma is None:
        dof = n - _N_COEF
        var = sse / dof if dof > 0 else math.inf
    else:
        var = sigma * sigma
    return SpinFit(t_ref=t_ref, coefficients=c, covariance=var * inv, n=n, residual_rms=rms)


def fit_spin(t, theta, sigma: float | None = None, period: float | None = FULL_TURN) -> SpinFit:
    """Quadratic least-squares fit of the rotation angles θ_i measured at times t_i (Section 3.2).

    t, theta: (n,) [s, rad], n ≥ 3 distinct times in increasing order; theta is unwrapped
    with `period` first (pass period=None if it is already continuous). sigma: the angle
    noise [rad] for the covariance (None: estimated from the residuals).
    """
    t = finite_array("t", t)
    theta = finite_array("theta", theta)
    if t.ndim != 1 or theta.shape != t.shape:
        raise InputError(f"t and theta have shapes {t.shape}, {theta.shape}; expected equal (n,)")
    if t.size < MIN_FRAMES:
        raise InputError(f"n = {t.size} angles given; the quadratic fit needs at least "
                         f"{MIN_FRAMES}")
    if np.any(np.diff(t) <= 0.0):
        raise InputError("t must be strictly increasing")
    if sigma is not None:
        sigma = positive("sigma", sigma)
    if period is not None:
        theta = unwrap_angles(theta, positive("period", period))
    t_ref = float(t[0])
    tau = t - t_ref
    a = np.stack([np.ones_like(tau), tau, tau * tau], axis=-1)
    fit = _solve_normal(a.T @ a, a.T @ theta, float(theta @ theta), t.size, sigma, t_ref)
    if fit is None:
        raise InputError("t does not determine a quadratic (times too close together)")
    return fit


@dataclass(frozen=True)
class DecayEstimate:
    """The spin's decay rate λ [1/s] of ω̇_o = −λ ω_o, with its prior N(0, σ_p²).

    `measured` ± `measured_sigma` is λ read off the fit alone (NaN when the spin is too slow
    to show it); `mean` ± `sigma` the Gaussian posterior with the prior; `rate` = max(0,
    mean) is the posterior's mode once λ ≥ 0 is imposed (the air only damps a spin): the
    value the planner uses.
    """

    rate: float
    sigma: float
    mean: float
    measured: float
    measured_sigma: float


def estimate_decay(fit: SpinFit, t_first: float, t_last: float,
                   prior_sigma: float = DECAY_PRIOR_SIGMA) -> DecayEstimate:
    """λ from the curvature of a quadratic fit of angles taken over [t_first, t_last] [s].

    Under ω̇ = −λω, θ̈ = −λω; a least-squares quadratic over evenly spaced frames has
    2 c2 = θ̈ at the middle t_m of its span (exact up to a cubic), so λ = −2 c2 / ω(t_m) with
    ω(t_m) = c1 + 2 c2 τ_m from the fit, and its variance gᵀ C g by the delta method,
    g = ∂λ/∂(c0, c1, c2) = (0, 2 c2, −2 c1) / ω(t_m)². Combined with the prior N(0,
    prior_sigma²) [1/s] as two Gaussians (precisions add).
    """
    prior_sigma = positive("prior_sigma", prior_sigma)
    c, C = fit.coefficients, fit.covariance
    tau_m = 0.5 * (float(t_first) + float(t_last)) - fit.t_ref
    w = float(c[1] + 2.0 * c[2] * tau_m)
    measured = measured_sigma = math.nan
    precision, weighted = 1.0 / prior_sigma**2, 0.0
    if math.isfinite(w) and w != 0.0:
        g = np.array([0.0, 2.0 * c[2], -2.0 * c[1]]) / (w * w)
        var = float(g @ C @ g)
        if math.isfinite(var) and var > 0.0:
            measured, measured_sigma = -2.0 * float(c[2]) / w, math.sqrt(var)
            precision += 1.0 / var
            weighted = measured / var
    mean = weighted / precision
    return DecayEstimate(rate=max(0.0, mean), sigma=math.sqrt(1.0 / precision), mean=mean,
                         measured=measured, measured_sigma=measured_sigma)


class SpinTracker:
    """Online quadratic fit of θ_o(t): one `add(t, angle)` per frame with a detected angle.

    Each angle (known modulo `period`) is unwrapped against the current fit's prediction at
    t once the fit exists (so several missed frames do not break unwrapping), else against
    the previous angle. Once `gate_after` angles are in, an angle farther than `gate_sigma`
    standard deviations (of measurement noise and prediction together) from the prediction
    is rejected and counted. The fit is updated by accumulating the normal equations, so an
    update costs O(1).
    """

    def __init__(self, angle_sigma: float = math.radians(1.5), period: float = FULL_TURN,
                 gate_sigma: float = 5.0, gate_after: int = 8):
        self.angle_sigma = positive("angle_sigma", angle_sigma)  # detector noise [rad]
        self.period = positive("period", period)                 # symmetry period [rad]
        self.gate_sigma = positive("gate_sigma", gate_sigma)
        self.gate_after = max(int(gate_after), MIN_FRAMES + 1)
        self.n_rejected = 0
        self._t_ref: float | None = None
        self._last: tuple[float, float] | None = None   # (t, unwrapped θ)
        self._ata = np.zeros((_N_COEF, _N_COEF))
        self._atb = np.zeros(_N_COEF)
        self._btb = 0.0
        self._n = 0
        self._fit: SpinFit | None = None

    @property
    def n(self) -> int:
        """Number of angles in the fit."""
        return self._n

    @property
    def fit(self) -> SpinFit | None:
        """The current fit, None before three angles at distinct times."""
        return self._fit

    def add(self, t: float, angle: float) -> bool:
        """Add the angle measured at time t; returns whether it was accepted into the fit.

        Non-finite values and times not after the previous angle are refused (not counted
        as outliers); outliers beyond the gate are refused and counted in `n_rejected`.
        """
        if not (math.isfinite(t) and math.isfinite(angle)):
            return False
        if self._last is not None and t <= self._last[0]:
            return False
        if self._fit is not None:
            theta_pred, _, theta_sigma, _ = self._fit.at(t)
            theta = angle + self.period * round((theta_pred - angle) / self.period)  # unwrap_to
            if self._n >= self.gate_after:
                scale = math.hypot(self.angle_sigma, theta_sigma)
                if abs(theta - theta_pred) > self.gate_sigma * scale:
                    self.n_rejected += 1
                    return False
        elif self._last is not None:
            theta = float(unwrap_to(angle, self._last[1], self.period))
        else:
            theta = float(angle)
            self._t_ref = float(t)
        t_ref = self._t_ref
        assert t_ref is not None  # set by the first angle
        tau = t - t_ref
        row = np.array([1.0, tau, tau * tau])
        self._ata += np.outer(row, row)
        self._atb += row * theta
        self._btb += theta * theta
        self._n += 1
        self._last = (float(t), theta)
        if self._n >= MIN_FRAMES:
            fit = _solve_normal(self._ata, self._atb, self._btb, self._n, self.angle_sigma,
                                t_ref)
            if fit is not None:
                self._fit = fit
        return True

    def decay(self, prior_sigma: float = DECAY_PRIOR_SIGMA) -> DecayEstimate | None:
        """The decay rate from the current fit over its angles' span (`estimate_decay`);
        None before the fit exists."""
        if self._fit is None or self._last is None or self._t_ref is None:
            return None
        return estimate_decay(self._fit, self._t_ref, self._last[0], prior_sigma)

    def predict(self, t) -> SpinExtrapolation | None:
        """θ_o, ω_o and their σ at times t from the current fit; None before it exists."""
        return None if self._fit is None else self._fit.predict(t)


def constant_rate_filter(t, theta, sigma: float, initial_variance: float = 100.0):
    """Kalman filter on (θ_o, ω_o) with dθ/dt = ω_o, dω/dt = 0 (the "second EKF" of Section 3.2).

    The model is linear, so this is a plain Kalman filter; with no process noise (as the paper
    describes it) its gain decays like 1/n and ω_o "barely updates after the first few frames"
    when the true ω_o drifts. t, theta: (n,) [s, rad], theta continuous; sigma: angle noise
    [rad]; P₀ = initial_variance · I. Returns θ̂ (n,), ω̂ (n,) and σ_ω (n,) after each frame.
    """
    t = finite_array("t", t)
    theta = finite_array("theta", theta)
    r = positive("sigma", sigma) ** 2
    x = np.array([theta[0], 0.0])
    P = np.eye(2) * positive("initial_variance", initial_variance)
    out = np.empty((3, t.size))
    t_prev = t[0]
    for k in range(t.size):
        dt = t[k] - t_prev
        F = np.array([[1.0, dt], [0.0, 1.0]])
        x, P = F @ x, F @ P @ F.T
        gain = P[:, 0] / (P[0, 0] + r)                      # H = (1, 0)
        x = x + gain * (theta[k] - x[0])
        P = P - np.outer(gain, P[0, :])
        out[:, k] = x[0], x[1], math.sqrt(P[1, 1])
        t_prev = t[k]
    return out[0], out[1], out[2]
