"""A batch MAP estimate of a flight from its samples so far, with its Laplace covariance.

The estimator the Cramér–Rao floor (`wambat.estimation.floor`) is the bound of: the flight's
parameters θ = (p₀, v₀, e_d, k) at its first sample (k = e_m·ω, the model of eq. (35) with ω
input 1) that maximize the posterior of the samples up to the plan time,

    θ̂ = argmin_θ  Σ_i |w_i(θ)|² + ((e_d − μ_ed)/σ_ed)² + ((k − μ_k)/σ_k)²,

w_i the whitened residuals of the samples z_i (2,) [m] under the noise model of the floor and
of the chain's EKF: n_c(t_i) = σ_c(t_i) ε_c(t_i), ε_c an AR(1) (Gauss–Markov) process of
correlation time τ_c, so w_0 = r_0 / σ_0 and w_i = (r_i − s r_{i−1}) / (σ_i √(1 − ρ²)),
ρ = exp(−Δt/τ_c), s = ρ σ_i / σ_{i−1}, r_i = p(t_i; θ) − z_i (white noise: τ = 0, w_i = r_i/σ_i).
The model p(t; θ) is the RK4 predictor of (35) (`wambat.model.flight.rk4`), solved by
Levenberg–Marquardt on central-difference Jacobians of the whole batch at once. The Laplace
covariance of θ̂ is (JᵀJ)⁻¹ at the solution (J including the prior's rows): for the normal
prior the Bayesian
Cramér–Rao bound's F⁻¹ evaluated at θ̂ instead of the truth. Samples whose whitened residual
χ² exceeds the gate after a fit are dropped and the fit repeated (as the EKF gates them), at
most a third of them.

Unlike the EKF, which linearizes each sample once about the estimate of its time, the batch
relinearizes every sample about the final θ̂ (the iterated smoother), and its prior on the
coefficients need not be normal: with `prior_dof` = ν it is Student's t, whose −2 ln density
(ν + 1) ln(1 + u²/ν), u = (c − μ)/σ, enters as the squared row sign(u) √((ν + 1) ln(1 + u²/ν))
(a heavy-tailed prior pulls a flight far from the class less); options also make the
measurements Student's t (`noise_dof`, the same rows for the whitened residuals) and let the
coefficients change linearly in time (`drift`, a known rate). `predict` carries θ̂
and its covariance to any time by the model's sensitivity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wambat.errors import InputError
from wambat.estimation.ekf import DEFAULT_GATE_CHI2
from wambat.model.flight import GRAVITY, acceleration, rk4
from wambat.validate import finite_array, positive

__all__ = ["BatchFit", "map_fit", "predict"]

FIT_STEP = 0.01        # [s] RK4 step of the fitted model
DRIFT_STEP = 0.003     # [s] longest RK4 step of the model with drifting coefficients
FD_STEPS = np.array([1e-6, 1e-6, 1e-5, 1e-5, 1e-5, 1e-5])  # central differences of θ
MAX_ITERATIONS = 30
TOLERANCE = 1e-9       # relative change of the cost that ends the iterations
INIT_SAMPLES = 12      # the start value: a gravity-only line through the first samples
MAX_GATED_SHARE = 1 / 3


@dataclass(frozen=True)
class BatchFit:
    """The MAP estimate: θ̂ (6,) = (p₀ [m], v₀ [m/s], e_d, k) at the first sample and its
    Laplace covariance (6, 6); chi2 the samples' whitened χ² (2 per sample when the noise model
    holds), samples kept, gated (dropped) and the Levenberg–Marquardt iterations used."""

    theta: np.ndarray
    covariance: np.ndarray
    chi2: float
    samples: int
    gated: int
    iterations: int
    drift: tuple[float, float] = (0.0, 0.0)   # (ė_d, k̇) [1/s] the fit assumed


def _drifting(theta: np.ndarray, tau: np.ndarray, drift: tuple[float, float]
              ) -> tuple[np.ndarray, np.ndarray]:
    """p, v (B, T, 2) at the sorted times tau (T,) [s after the first sample] of (35) with
    e_d(t) = θ₄ + ė_d t, k(t) = θ₅ + k̇ t: classical RK4, each interval between two times
    (and from 0 to the first) in ceil(Δ / DRIFT_STEP) equal steps."""
    p, v = theta[:, :2].copy(), theta[:, 2:4].copy()
    P, V = np.empty((theta.shape[0], tau.size, 2)), np.empty((theta.shape[0], tau.size, 2))
    t = 0.0

    def acc(vel, time):
        return acceleration(vel, 1.0, (theta[:, 4] + drift[0] * time),
                            (theta[:, 5] + drift[1] * time))
    for j, t_j in enumerate(tau):
        n = max(1, math.ceil((t_j - t) / DRIFT_STEP - 1e-9))
        h = (t_j - t) / n
        for _ in range(n):
            k1v = acc(v, t)
            k2v = acc(v + 0.5 * h * k1v, t + 0.5 * h)
            k3v = acc(v + 0.5 * h * k2v, t + 0.5 * h)
            k4v = acc(v + h * k3v, t + h)
            p = p + h * (v + h / 6.0 * (k1v + k2v + k3v))   # eq. (35) integrated, p' = v
            v = v + h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v)
            t += h
        P[:, j], V[:, j] = p, v
    return P, V


def _positions(theta: np.ndarray, tau: np.ndarray,
               drift: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
    """(B, T, 2) model positions at tau (T,) [s after the first sample] for θ (B, 6)."""
    if drift != (0.0, 0.0):
        return _drifting(theta, tau, drift)[0]
    p, _ = rk4(theta[:, :2], theta[:, 2:4], 1.0, theta[:, 4], theta[:, 5],
               np.broadcast_to(tau, (theta.shape[0], tau.size)), max_step=FIT_STEP)
    return p


def _shifted(theta: np.ndarray) -> np.ndarray:
    """(13, 6): θ, then θ ± each central-difference step."""
    out = np.repeat(theta[None], 13, axis=0)
    for a in range(6):
        out[1 + 2 * a, a] += FD_STEPS[a]
        out[2 + 2 * a, a] -= FD_STEPS[a]
    return out


def _whitener(tau: np.ndarray, sd: np.ndarray, corr: tuple[float, float]):
    """The map r (B, n, 2) -> w (B, n, 2) of the AR(1) noise model at these samples."""
    rho = np.stack([np.exp(-np.diff(tau) / tc) if tc > 0.0 else np.zeros(tau.size - 1)
                    for tc in corr], axis=1)                   # (n − 1, 2)
    s = rho * sd[1:] / sd[:-1]
    scale = sd[1:] * np.sqrt(1.0 - rho * rho)

    def whiten(r: np.ndarray) -> np.ndarray:
        w = r / sd
        w[:, 1:] = (r[:, 1:] - s * r[:, :-1]) / scale
        return w
    return whiten


def _prior_rows(u: np.ndarray, dof: float) -> np.ndarray:
    """The prior's residual rows for the standardized coefficients u = (c − μ)/σ: u itself for
    the normal prior; sign(u) √((ν + 1) ln(1 + u²/ν)) for Student's t with ν degrees of freedom
    (its −2 ln density up to a constant, so that the squared rows are the exact cost)."""
    if math.isinf(dof):
        return u
    return np.sign(u) * np.sqrt((dof + 1.0) * np.log1p(u * u / dof))


def _residuals(theta: np.ndarray, tau, z, whiten, mean, inv_sd, dof=math.inf,
               drift=(0.0, 0.0)) -> np.ndarray:
    """(B, 2n + 2): the whitened residuals and the prior's rows, for θ (B, 6)."""
    w = whiten(_positions(theta, tau, drift) - z).reshape(theta.shape[0], -1)
    return np.concatenate([w, _prior_rows((theta[:, 4:] - mean) * inv_sd, dof)], axis=1)


def _solve(theta, tau, z, whiten, mean, inv_sd, dof, drift
           ) -> tuple[np.ndarray, np.ndarray, int]:
    """Levenberg–Marquardt from θ; returns θ̂, J at θ̂ and the iterations."""
    lam, it = 1e-3, 0
    f = _residuals(_shifted(theta), tau, z, whiten, mean, inv_sd, dof, drift)
    for it in range(1, MAX_ITERATIONS + 1):
        r = f[0]
        J = np.stack([(f[1 + 2 * a] - f[2 + 2 * a]) / (2 * FD_STEPS[a]) for a in range(6)],
                     axis=1)
        cost = float(r @ r)
        A, g = J.T @ J, J.T @ r
        while True:
            step = np.linalg.solve(A + lam * np.diag(np.diag(A)), -g)
            f_new = _residuals(_shifted(theta + step), tau, z, whiten, mean, inv_sd, dof,
                               drift)
            new = float(f_new[0] @ f_new[0])
            if new <= cost:
                theta, f, lam = theta + step, f_new, max(lam / 10.0, 1e-9)
                break
            lam *= 10.0
            if lam > 1e8:
                return theta, J, it
        if cost - new <= TOLERANCE * cost:
            break
    J = np.stack([(f[1 + 2 * a] - f[2 + 2 * a]) / (2 * FD_STEPS[a]) for a in range(6)], axis=1)
    return theta, J, it


def _start(tau: np.ndarray, z: np.ndarray, mean) -> np.ndarray:
    """θ from a line through the first samples with gravity known, coefficients at the prior."""
    n = min(INIT_SAMPLES, tau.size)
    a = np.stack([np.ones(n), tau[:n]], axis=1)
    lifted = z[:n] + np.stack([np.zeros(n), 0.5 * GRAVITY * tau[:n] ** 2], axis=1)
    c = np.linalg.lstsq(a, lifted, rcond=None)[0]
    return np.array([*c[0], *c[1], *mean])


def map_fit(t: np.ndarray, z: np.ndarray, variance: np.ndarray,
            prior: tuple[float, float, float, float], tau: tuple[float, float] = (0.0, 0.0),
            gate_chi2: float = DEFAULT_GATE_CHI2, initial: np.ndarray | None = None,
            prior_dof: float = math.inf, drift: tuple[float, float] = (0.0, 0.0),
            noise_dof: float = math.inf) -> BatchFit:
    """The MAP fit of the samples (see the module docstring).

    t: (n,) sample times [s], increasing, t[0] the first sample (θ's time); z: (n, 2) samples
    [m]; variance: (n,) or (n, 2) their noise variance [m²]; prior: (μ_ed, σ_ed, μ_k, σ_k);
    tau: (τ_x, τ_y) [s] AR(1) correlation times (0: white); initial: θ (6,) to start from (a
    previous plan time's θ̂), else a gravity-only line through the first samples; prior_dof:
    ν > 0 makes each coefficient's prior Student's t with ν degrees of freedom, location μ and
    scale σ (inf: normal); drift: (ė_d, k̇) [1/s], the coefficients' known rate of change
    (θ's e_d, k are then their values at the first sample, and the prior's μ too); noise_dof:
    ν > 2 makes each whitened residual Student's t with ν degrees of freedom and unit variance
    (scale √((ν − 2)/ν)), a heavy-tailed measurement (inf: normal; the gate stays χ²).
    """
    t = finite_array("t", t)
    z = finite_array("z", z, shape=(None, 2))
    if t.ndim != 1 or t.size < 4 or z.shape[0] != t.size or np.any(np.diff(t) <= 0.0):
        raise InputError(f"t has shape {t.shape} and z {z.shape}: map_fit needs n >= 4 "
                         f"increasing times and (n, 2) samples")
    var = finite_array("variance", variance)
    var = np.stack([var, var], axis=1) if var.ndim == 1 else var
    if var.shape != z.shape or np.any(var <= 0.0):
        raise InputError(f"variance has shape {var.shape} (samples {z.shape}) or is <= 0")
    mu_ed, sd_ed, mu_k, sd_k = (float(x) for x in prior)
    mean = np.array([mu_ed, mu_k])
    inv_sd = np.array([1.0 / positive("prior σ of e_d", sd_ed),
                       1.0 / positive("prior σ of k", sd_k)])
    for tc in tau:
        if not (math.isfinite(tc) and tc >= 0.0):
            raise InputError(f"tau = {tau!r} must be finite and >= 0")
    positive("gate_chi2", gate_chi2)
    if not noise_dof > 2.0:
        raise InputError(f"noise_dof = {noise_dof!r} must be > 2 (inf: normal noise)")
    t_scale = 1.0 if math.isinf(noise_dof) else math.sqrt((noise_dof - 2.0) / noise_dof)
    if not prior_dof > 0.0:   # inf allowed (the normal prior); nan and <= 0 refused
        raise InputError(f"prior_dof = {prior_dof!r} must be > 0 (inf: a normal prior)")
    tau_s = t - t[0]
    theta = _start(tau_s, z, mean) if initial is None else finite_array("initial", initial,
                                                                         shape=(6,)).copy()
    keep = np.ones(t.size, dtype=bool)
    iterations = 0
    while True:
        whiten = _whitener(tau_s[keep], np.sqrt(var[keep]), tau)

        def rows(r, whiten=whiten):   # the measurement's cost rows (normal or Student's t)
            return _prior_rows(whiten(r) / t_scale, noise_dof)
        theta, J, it = _solve(theta, tau_s[keep], z[keep], rows, mean, inv_sd, prior_dof,
                              drift)
        iterations += it
        w = whiten(_positions(theta[None], tau_s[keep], drift) - z[keep])[0]
        chi = np.sum(w * w, axis=1)
        over = np.flatnonzero(keep)[chi > gate_chi2]
        if over.size == 0 or (~keep).sum() + over.size > MAX_GATED_SHARE * t.size:
            break
        keep[over] = False
    return BatchFit(theta, np.linalg.inv(J.T @ J), float(chi.sum()), int(keep.sum()),
                    int((~keep).sum()), iterations, drift)


def predict(fit: BatchFit, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position (2,) [m], velocity (2,) [m/s] and their covariance (4, 4) at t [s after the
    first sample], from θ̂ and its covariance by the model's sensitivity ∂(p, v)(t)/∂θ."""
    if not (math.isfinite(t) and t >= 0.0):
        raise InputError(f"t = {t!r} must be finite and >= 0 (seconds after the first sample)")
    T = _shifted(fit.theta)
    if fit.drift != (0.0, 0.0):
        p, v = _drifting(T, np.array([float(t)]), fit.drift)
    else:
        p, v = rk4(T[:, :2], T[:, 2:4], 1.0, T[:, 4], T[:, 5], np.full((13, 1), float(t)),
                   max_step=FIT_STEP)
    x = np.concatenate([p[:, 0], v[:, 0]], axis=1)   # (13, 4)
    G = np.stack([(x[1 + 2 * a] - x[2 + 2 * a]) / (2 * FD_STEPS[a]) for a in range(6)], axis=1)
    return x[0, :2], x[0, 2:], G @ fit.covariance @ G.T
