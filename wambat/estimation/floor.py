"""The best any estimator can do from a flight's samples up to the plan time (issue 17).

For one measured flight and plan time t_p: the Bayesian Cramér–Rao bound of the flight's
parameters θ = (p₀, v₀, e_d, k) at its first sample (k = e_m·ω, the model of eq. (35) with
ω input 1) from the samples up to t_p,

    F = Σ_i J_iᵀ R_i⁻¹ J_i + diag(0, 0, 0, 0, 1/σ_ed², 1/σ_k²),   C_θ = F⁻¹,

J_i = ∂p(t_i)/∂θ (2, 6) the model's sensitivity at the flight's own whole-flight fit (the
best stand-in for its true parameters), R_i = diag(r_x, r_y) the measured noise of sample i
(the chain's R(t), from the other flights), and the class prior on the coefficients (the
other flights' spread, the chain's online prior; p₀, v₀ get none, as the chain's diffuse P₀).
Propagated by the same model's sensitivity G = ∂p(t_T)/∂θ to the target sample t_T:
C_T = G C_θ Gᵀ (2, 2) [m²], the least covariance of any unbiased prediction of the model's
position there (the state at t_p is a function of θ, so this is the bound of the state at t_p
carried to the target). The prediction is compared with the measured target sample, which
the model misses by the hindsight fit's own residual there, b = p_own(t_T) − z_T (2,) [m]
(model error and that sample's noise: no estimator of this model removes it). The expected
squared error is then at least |b|² + tr C_T.

A class's floor: per flight the error |b + ε|, ε ~ N(0, C_T), drawn `draws` times (seeded);
the median and the worst over the class in each draw; their means, and the fraction of draws
meeting a target (median ≤ 6 mm and worst ≤ 15 mm at 0.15 s, issue 17). It is a bound under
the model (constant coefficients, Gaussian white noise of the measured R(t)): correlated
noise only raises it; an estimator that models what the constant-coefficient model cannot
(the class's residual template at the target) could go below the |b| part.
Sensitivities by central differences of the RK4 predictor (`wambat.model.flight.rk4`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wambat.errors import InputError
from wambat.model.flight import rk4
from wambat.validate import positive

__all__ = ["ErrorParts", "FloorPoint", "FloorSummary", "bound", "error_parts", "summarize_floor"]

STEPS = np.array([1e-5, 1e-5, 1e-4, 1e-4, 1e-4, 1e-4])  # central-difference steps of θ
FD_MAX_STEP = 0.01  # [s] RK4 step of the sensitivities
DEFAULT_DRAWS = 4000
TARGET_MEDIAN = 0.006  # [m] issue 17's target at 0.15 s
TARGET_WORST = 0.015


@dataclass(frozen=True)
class FloorPoint:
    """One flight at one plan time: the bound at its target sample."""

    t_plan: float
    samples: int              # samples up to t_p used
    covariance: np.ndarray    # (2, 2) C_T [m²]
    model_error: np.ndarray   # (2,) b = p_own(t_T) − z_T [m]
    name: str = ""            # the flight's

    @property
    def rms_m(self) -> float:
        """√(|b|² + tr C_T) [m]: the least rms error of a prediction of this sample."""
        return math.sqrt(float(self.model_error @ self.model_error + np.trace(self.covariance)))

    @property
    def crb_rms_m(self) -> float:
        """√tr C_T [m]: the bound's noise part alone."""
        return math.sqrt(float(np.trace(self.covariance)))


@dataclass(frozen=True)
class FloorSummary:
    """A class at one plan time: the floor's expected median and worst error [m]."""

    median_m: float        # mean over draws of the class median of |b + ε|
    worst_m: float         # mean over draws of the class maximum
    median_rms_m: float    # median over flights of √(|b|² + tr C_T)
    median_crb_rms_m: float  # median of √tr C_T
    median_model_error_m: float  # median |b|
    target_fraction: float  # fraction of draws with median ≤ 6 mm and worst ≤ 15 mm


def _positions(theta: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """(m, T, 2) model positions at times tau (T,) after the first sample for θ (m, 6)."""
    p, _ = rk4(theta[:, :2], theta[:, 2:4], 1.0, theta[:, 4], theta[:, 5],
               np.broadcast_to(tau, (theta.shape[0], tau.size)), max_step=FD_MAX_STEP)
    return p


def _information(t: np.ndarray, variance: np.ndarray, theta: np.ndarray,
                 prior_sigma: tuple[float, float], t_plan: float, tau: tuple[float, float]):
    """(samples used (n_use,), whitened J (6, n_use, 2), F (6, 6), G (2, 6), whitening)."""
    positive("t_plan", t_plan)
    var = np.asarray(variance, dtype=float)
    var = np.stack([var, var], axis=1) if var.ndim == 1 else var
    use = np.flatnonzero(t[:-1] <= t_plan + 1e-9)
    if use.size < 3:
        raise InputError(f"t_plan = {t_plan!r} s leaves {use.size} samples: the bound needs 3")
    since = np.append(t[use] - t[0], t[-1] - t[0])       # [s] after the first sample
    shifted = theta + np.concatenate([np.diag(STEPS), -np.diag(STEPS)])  # (12, 6)
    p = _positions(shifted, since)
    jac = (p[:6] - p[6:]) / (2.0 * STEPS[:, None, None])   # (6, T, 2): ∂p(t_i)/∂θ_a
    J, G = jac[:, :-1, :], jac[:, -1, :].T                  # (6, n_use, 2), (2, 6)
    sd = np.sqrt(var[use])                                   # (n_use, 2) σ_i per coordinate
    rho = np.stack([np.exp(-np.diff(t[use]) / tc) if tc > 0.0 else np.zeros(use.size - 1)
                    for tc in tau], axis=1)                  # (n_use − 1, 2)
    def whiten(r: np.ndarray) -> np.ndarray:                 # (..., n_use, 2)
        w = r / sd
        w[..., 1:, :] = ((r[..., 1:, :] - rho * (sd[1:] / sd[:-1]) * r[..., :-1, :])
                         / (sd[1:] * np.sqrt(1.0 - rho * rho)))
        return w
    white = whiten(J)                                        # whitened sensitivities
    F = np.einsum("aic,bic->ab", white, white)               # Jᵀ Σ⁻¹ J
    F[4, 4] += 1.0 / positive("prior σ of e_d", prior_sigma[0]) ** 2
    F[5, 5] += 1.0 / positive("prior σ of k", prior_sigma[1]) ** 2
    return use, since, white, F, G, whiten


def bound(t: np.ndarray, z: np.ndarray, variance: np.ndarray, theta: np.ndarray,
          prior_sigma: tuple[float, float], t_plan: float, name: str = "",
          tau: tuple[float, float] = (0.0, 0.0)) -> FloorPoint:
    """The bound for one flight (see the module docstring).

    t: (n,) sample times from the first sample [s], the last one the target; z: (n, 2)
    samples [m]; variance: (n,) or (n, 2) noise variance per sample [m²]; theta: (6,) the
    own fit's (p₀, v₀, e_d, k) at t[0]; prior_sigma: (σ_ed, σ_k) of the class prior; tau:
    (τ_x, τ_y) [s] of AR(1) noise (`wambat.estimation.correlated`; 0: white), whose inverse
    covariance enters F through the whitened sensitivities (J_i − s J_{i−1}) / (σ_i √(1 − ρ²)),
    s = ρ σ_i / σ_{i−1}, ρ = exp(−Δt/τ).
    """
    use, since, _, F, G, _ = _information(t, variance, theta, prior_sigma, t_plan, tau)
    C = np.linalg.inv(F)
    own = _positions(theta[None, :], since[-1:])[0, 0]
    return FloorPoint(t_plan, int(use.size), G @ C @ G.T, own - z[-1], name)


@dataclass(frozen=True)
class ErrorParts:
    """The MAP estimate's error at the target sample, linearized about the own fit θ (2,) [m]
    each: error ≈ model_error + prior_part + noise_part."""

    model_error: np.ndarray   # b = p_own(t_T) − z_T
    prior_part: np.ndarray    # G C F_p (μ − θ): the class prior's pull on this flight
    noise_part: np.ndarray    # −G C Jᵀ Σ⁻¹ (p_own − z): these samples' realized noise
    # Their expected covariances (2, 2) [m²] under the model: the noise part's G C Jᵀ Σ⁻¹ J C Gᵀ
    # and, for θ drawn from the prior, the prior part's G C F_p C Gᵀ; the two sum to C_T.
    noise_covariance: np.ndarray
    prior_covariance: np.ndarray

    @property
    def error(self) -> np.ndarray:
        return self.model_error + self.prior_part + self.noise_part


def error_parts(t: np.ndarray, z: np.ndarray, variance: np.ndarray, theta: np.ndarray,
                prior: tuple[float, float, float, float], t_plan: float,
                tau: tuple[float, float] = (0.0, 0.0), target: np.ndarray | None = None
                ) -> ErrorParts:
    """Where a flight's MAP error comes from (the estimator the bound is of; with q = 0 the
    chain's EKF equals it, `wambat.estimation.real_batch`): linearizing the MAP normal
    equations about θ = the own fit, δθ = C [F_p (μ − θ) − Jᵀ Σ⁻¹ (p(θ) − z)], C = F⁻¹,
    and the error at the target b + G δθ. Arguments as `bound`; prior = (μ_ed, σ_ed, μ_k,
    σ_k); z (n, 2) the samples the estimator saw; target (2,): the measured target sample
    (default z[-1])."""
    use, since, white, F, G, whiten = _information(t, variance, theta, prior[1::2], t_plan, tau)
    C = np.linalg.inv(F)
    p = _positions(theta[None, :], since)[0]                 # (n_use + 1, 2)
    w = whiten(p[:-1] - z[use])                              # (n_use, 2)
    mu = np.array([0, 0, 0, 0, prior[0], prior[2]], dtype=float)
    fp = np.diag([0, 0, 0, 0, prior[1] ** -2, prior[3] ** -2])
    zt = z[-1] if target is None else np.asarray(target, dtype=float)
    return ErrorParts(p[-1] - zt, G @ C @ fp @ (mu - theta),
                      -G @ C @ np.einsum("aic,ic->a", white, w),
                      G @ C @ (F - fp) @ C @ G.T, G @ C @ fp @ C @ G.T)


def summarize_floor(points: list[FloorPoint], draws: int = DEFAULT_DRAWS,
                    seed: int = 0) -> FloorSummary:
    """The class's floor at one plan time from its flights' bounds (seeded draws)."""
    rng = np.random.default_rng(seed)
    err = np.empty((draws, len(points)))
    for j, fp in enumerate(points):
        eps = rng.multivariate_normal(np.zeros(2), fp.covariance, size=draws)
        err[:, j] = np.linalg.norm(fp.model_error + eps, axis=1)
    med, worst = np.median(err, axis=1), np.max(err, axis=1)
    return FloorSummary(
        float(np.mean(med)), float(np.mean(worst)),
        float(np.median([fp.rms_m for fp in points])),
        float(np.median([fp.crb_rms_m for fp in points])),
        float(np.median([np.linalg.norm(fp.model_error) for fp in points])),
        float(np.mean((med <= TARGET_MEDIAN) & (worst <= TARGET_WORST))))
