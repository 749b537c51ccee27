"""A batch (smoother) alternative to the chain's EKF on the measured flights (issue 17).

At each plan time t_p the flight model (35) is fitted to all of the flight's samples up to
t_p at once — maximum a posteriori over θ = (p₀, v₀, e_d, k) at the first sample (k = e_m·ω),
with the class coefficients as a prior — and the fit predicts the last pre-bounce sample, as
the whole-flight hindsight fit does with every sample. The samples and their variances are the
chain's own (`real_chain.prepare`: the other flights' residual template subtracted, R(t)
calibrated on their NIS), so the batch and the EKF see the same data. Options
(`BatchSettings`):

- `noise`: "isotropic" (the chain's R(t)) or "per_coordinate" (R(t) split between x and y by
  the other flights' robust residual scatter per coordinate: the samples scatter 1.7-2.4 x
  more along x, the track, than in y);
- `ar1`: time-correlated noise, ε_i = ρ ε_{i-1} + w_i per coordinate, ρ the other flights'
  lag-one autocorrelation of their normalized own-fit residuals over the first 0.25 s; the
  residuals are whitened, (r_i/σ_i - ρ r_{i-1}/σ_{i-1}) / √(1 - ρ²) (a shaping filter);
- `launch_prior` > 0: the prior on the whole θ is the other flights' own-fit θ, mean and this
  multiple of their covariance (`real_chain`'s launch prior); 0: only (e_d, k) ~ class prior.

Samples whose whitened residual exceeds the EKF's χ² gate after a first fit are dropped and
the fit repeated (the EKF gates them). With q = 0 and a diffuse start the EKF *is* this
least-squares problem solved recursively (up to its linearization), which is what the
measurement shows (docs/estimation.md). Only samples up to t_p and the other flights' fits are
used; the figures come from `python -m wambat.studies.chain_variants`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from wambat.errors import InputError
from wambat.estimation.ekf import DEFAULT_GATE_CHI2
from wambat.estimation.real_chain import (
    ChainFlight,
    ChainPoint,
    ChainSettings,
    ChainSummary,
    _launch_priors,
    _residuals,
    prepare,
    summarize,
)
from wambat.model.flight import GRAVITY
from wambat.model.flight._inputs import broadcast_inputs
from wambat.model.flight.rk4 import integrate

__all__ = ["NOISE_MODELS", "BatchSettings", "batch_chain"]

NOISE_MODELS = ("isotropic", "per_coordinate")
FIT_STEP = 0.01         # [s] RK4 step of the fitted model (< 1e-7 m from the reference)
CORRELATION_WINDOW = 0.25  # [s] the first samples whose residuals give ρ and the x/y split
MAX_RHO = 0.9           # bound on the AR(1) coefficient
GN_ITERATIONS = 15      # Gauss-Newton iterations (converges in 3-6)
FD_STEPS = np.array([1e-6, 1e-6, 1e-5, 1e-5, 1e-5, 1e-5])  # central differences in θ
INIT_SAMPLES = 12       # start value: gravity-only line fit of the first samples


@dataclass(frozen=True)
class BatchSettings:
    """How the batch fit weighs the samples and what it assumes before them."""

    noise: str = "isotropic"
    ar1: bool = False
    launch_prior: float = 0.0

    def __post_init__(self):
        if self.noise not in NOISE_MODELS:
            raise InputError(f"noise = {self.noise!r} is not one of {list(NOISE_MODELS)}")
        if not (math.isfinite(self.launch_prior) and self.launch_prior >= 0.0):
            raise InputError(f"launch_prior = {self.launch_prior!r} must be >= 0")


def _positions(theta: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """p, v (B, n, 2) at times tau (n,) from the first sample, for θ (B, 6)."""
    B = theta.shape[0]
    fi = broadcast_inputs(theta[:, :2], theta[:, 2:4], np.ones(B), theta[:, 4], theta[:, 5])
    return integrate(fi, np.full(B, float(tau[-1])), FIT_STEP, GRAVITY)(
        np.broadcast_to(tau, (B, tau.size)))


def _whiten(r: np.ndarray, sigma: np.ndarray, rho: np.ndarray) -> np.ndarray:
    """r (B, n, 2) residuals, sigma (n, 2), rho (2,) -> (B, n, 2) white residuals."""
    x = r / sigma
    w = x.copy()
    w[:, 1:] = (x[:, 1:] - rho * x[:, :-1]) / np.sqrt(1.0 - rho ** 2)
    return w


def _jacobian(fun, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """fun(θ (B, 6)) -> (B, m): value at θ (m,) and central-difference Jacobian (m, 6)."""
    T = np.repeat(theta[None], 13, axis=0)
    for i in range(6):
        T[1 + 2 * i, i] += FD_STEPS[i]
        T[2 + 2 * i, i] -= FD_STEPS[i]
    F = fun(T)
    return F[0], np.stack([(F[1 + 2 * i] - F[2 + 2 * i]) / (2 * FD_STEPS[i])
                           for i in range(6)], axis=1)


def _fit(tau, z, sigma, rho, mean, W):
    """MAP θ (6,) and its covariance: whitened residuals and W (θ - mean) (prior) in least
    squares by Gauss-Newton; returns θ, covariance, the samples' χ² and the kept mask."""
    n = min(INIT_SAMPLES, tau.size)
    a = np.stack([np.ones(n), tau[:n]], axis=1)
    lifted = z[:n] + np.stack([np.zeros(n), 0.5 * GRAVITY * tau[:n] ** 2], axis=1)
    c = np.linalg.lstsq(a, lifted, rcond=None)[0]
    theta = np.array([*c[0], *c[1], mean[4], mean[5]])
    keep = np.ones(tau.size, dtype=bool)
    for _ in range(2):  # fit, drop the gated samples, refit
        t_k, z_k, s_k = tau[keep], z[keep], sigma[keep]

        def residuals(T, t_k=t_k, z_k=z_k, s_k=s_k):
            p, _ = _positions(T, t_k)
            w = _whiten(p - z_k, s_k, rho).reshape(T.shape[0], -1)
            return np.concatenate([w, (T - mean) @ W.T], axis=1)

        for _ in range(GN_ITERATIONS):
            r, J = _jacobian(residuals, theta)
            step = np.linalg.lstsq(J, -r, rcond=None)[0]
            theta = theta + step
            if np.all(np.abs(step) < 1e-10 + 1e-8 * np.abs(theta)):
                break
        p, _ = _positions(theta[None], tau)
        w = _whiten(p - z, sigma, rho)[0]
        gated = np.sum(w ** 2, axis=1) > DEFAULT_GATE_CHI2
        if not gated.any() or gated.sum() > tau.size // 3:
            break
        keep = ~gated
    r, J = _jacobian(residuals, theta)
    chi = float(r[: 2 * int(keep.sum())] @ r[: 2 * int(keep.sum())])
    return theta, np.linalg.inv(J.T @ J), chi, keep


def _noise_shape(flights, j, res, zs, var, s: BatchSettings):
    """The other flights' x/y split of the variance (2,) and AR(1) ρ (2,)."""
    split, rho = np.ones(2), np.zeros(2)
    xs = []
    for i, f in enumerate(flights):
        if i == j:
            continue
        early = f.t <= CORRELATION_WINDOW
        r = (res[i] - (f.z - zs[i]))[early] / np.sqrt(var[i][early])[:, None]  # template off
        xs.append(r)
    if s.noise == "per_coordinate":
        mad = np.median(np.abs(np.concatenate(xs)), axis=0)
        split = mad ** 2 / np.mean(mad ** 2)
    if s.ar1:
        num = sum(np.sum(x[1:] * x[:-1], axis=0) for x in xs)
        den = sum(np.sum(x * x, axis=0) for x in xs)
        rho = np.clip(num / den, 0.0, MAX_RHO)
    return split, rho


def _priors(flights: Sequence[ChainFlight], s: BatchSettings):
    if s.launch_prior > 0.0:
        out = []
        for mean, cov in _launch_priors(flights, s.launch_prior):
            out.append((np.array(mean), np.linalg.cholesky(np.linalg.inv(np.array(cov))).T))
        return out
    return [(np.array([0, 0, 0, 0, f.e_d, f.k], dtype=float),
             np.diag([0, 0, 0, 0, 1 / f.e_d_sigma, 1 / f.k_sigma])) for f in flights]


def _point(f: ChainFlight, t_p, idx, theta, C, chi, keep, sigma2_last) -> ChainPoint:
    t_e, t_target = float(f.t[idx[-1]]), float(f.t[-1])
    tau = np.array([0.0, t_e - f.t[0], t_target - f.t[0]])

    def ends(T):
        p, v = _positions(T, tau)
        return np.concatenate([p[:, 1], v[:, 1], p[:, 2]], axis=1)  # (B, 6): p, v at t_e; target

    x, J = _jacobian(ends, theta)
    P = J @ C @ J.T
    p_own, v_own = (a[0] for a in f.own(np.array([t_e])))
    u = v_own / np.linalg.norm(v_own)
    p_ideal, _ = _positions(np.array([[*p_own, *v_own, f.e_d, f.k]]),
                            np.array([0.0, t_target - t_e]))
    d = np.concatenate([x[:2] - p_own, x[2:4] - v_own])
    miss = x[4:] - f.z[-1]
    S = P[4:, 4:] + np.diag(sigma2_last)
    return ChainPoint(
        t_p, t_e, False, float(np.linalg.norm(miss)),
        float(np.linalg.norm(p_ideal[0, 1] - f.z[-1])), float((x[2:4] - v_own) @ u),
        float(math.sqrt(u @ P[2:4, 2:4] @ u)), float(d @ np.linalg.solve(P[:4, :4], d)),
        float(math.sqrt(np.trace(P[4:, 4:]))), float(miss @ np.linalg.solve(S, miss)),
        chi, int(keep.sum()), False, int((~keep).sum()), 0, float(np.median(sigma2_last)))


def batch_chain(flights: Sequence[ChainFlight], chain: ChainSettings | None = None,
                settings: BatchSettings | None = None) -> tuple[ChainSummary, ...]:
    """Per plan time of `chain`, the batch fit's summary over the class (leave-one-out).

    `converged` counts nothing here (no convergence test); `gated_frames` counts the samples
    dropped by the gate; `mean_nis` is the whitened χ² per sample (2 when consistent)."""
    c = chain or ChainSettings()
    s = settings or BatchSettings()
    zs, var = prepare(flights, c)
    res = [_residuals(f) for f in flights]
    priors = _priors(flights, s)
    points: list[list[ChainPoint]] = []
    for j, f in enumerate(flights):
        split, rho = _noise_shape(flights, j, res, zs, var, s)
        sigma = np.sqrt(var[j][:, None] * split)  # (n, 2)
        mean, W = priors[j]
        row = []
        for t_p in sorted(c.plan_times):
            idx = np.flatnonzero((f.t <= t_p + 1e-9) & (np.arange(f.t.size) < f.t.size - 1))
            theta, C, chi, keep = _fit(f.t[idx] - f.t[0], zs[j][idx], sigma[idx], rho, mean, W)
            row.append(_point(f, t_p, idx, theta, C, chi, keep, sigma[-1] ** 2))
        points.append(row)
    return tuple(summarize([pts[k] for pts in points]) for k in range(len(c.plan_times)))
