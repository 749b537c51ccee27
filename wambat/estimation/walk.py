"""The coefficients' random-walk rate from other flights: split-flight fits (issue 17).

The chain's EKF can carry e_d and k = e_m·ω as random walks, d e_d = √q_ed dW (density q
[1/s] per unit of the coefficient squared; `EKFSettings.coefficient_process_noise`), to stand
for coefficients that change along a flight (spin decay, speed-dependent drag). Its rate is
derived here from flights other than the one it is used on, never chosen on the flight's error:

Each other flight i is fitted twice by the MAP fit of `wambat.estimation.batch` with a flat
prior (σ_ed = 1, σ_k = 10, far wider than any flight's values), once on its samples in
[0, T_i/2] and once on those in [T_i/2, T_i] (each with its own start state; T_i its last
sample), white noise of one variance scaled by the fit's own χ² per degree of freedom, so its
Laplace variances V_1, V_2 of (e_d, k) are the fit's noise. Under a random walk the two window
estimates differ by Δ with Var Δ = q T/3 + V_1 + V_2: for the mean of a Wiener process W over
two adjacent windows of length h = T/2,

    Var(ā₂ − ā₁) = (1/h²) ∫₀ʰ ∫₀ʰ (h − |s − u|) ds du = 2h/3 = T/3,

taking each window's estimate as the uniform mean of the coefficient over it (an
approximation: the position's sensitivity to e_d grows along the window, so the fit weighs its
end more). For flight j: q = max(0, (S_Δ − mean(V_1 + V_2)) / (mean(T)/3)) over the flights
i ≠ j, S_Δ the variance of Δ about its mean over them (the class's systematic change between
the halves, the part the chain's residual template stands for, removed), per coefficient.
Only each flight's own samples enter its split fits; the rate of flight j uses no sample of j.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from wambat.errors import InputError
from wambat.estimation.batch import map_fit

__all__ = ["SplitDrift", "leave_one_out_drift_rates", "leave_one_out_walk_rates", "split_drift"]

FLAT_PRIOR_SIGMA = (1.0, 10.0)   # σ_ed, σ_k of the split fits: no prior in effect
SPLIT_VARIANCE = 4e-6            # [m²] start noise variance; rescaled by the fit's χ²/dof
MIN_WINDOW_SAMPLES = 8


@dataclass(frozen=True)
class SplitDrift:
    """One flight: (e_d, k) of its second half minus its first, delta (2,); their Laplace
    variances summed, variance (2,); the flight's span T [s]."""

    delta: np.ndarray
    variance: np.ndarray
    span: float


def _window(t: np.ndarray, z: np.ndarray, prior_mean: tuple[float, float]):
    n = t.size
    fit = map_fit(t, z, np.full(n, SPLIT_VARIANCE),
                  (prior_mean[0], FLAT_PRIOR_SIGMA[0], prior_mean[1], FLAT_PRIOR_SIGMA[1]))
    scale = fit.chi2 / max(2 * fit.samples - 6, 1)     # residual variance / the assumed one
    return fit.theta[4:], scale * np.diag(fit.covariance)[4:]


def split_drift(t: np.ndarray, z: np.ndarray,
                prior_mean: tuple[float, float] = (0.1, 0.0)) -> SplitDrift:
    """The flight's split-fit drift. t: (n,) [s], z: (n, 2) [m] (its pre-bounce samples);
    prior_mean: the flat prior's (e_d, k) centre (immaterial at its width)."""
    t = np.asarray(t, dtype=float)
    span = float(t[-1] - t[0])
    first = t - t[0] <= span / 2
    if first.sum() < MIN_WINDOW_SAMPLES or (~first).sum() < MIN_WINDOW_SAMPLES:
        raise InputError(f"flight of {t.size} samples over {span:.3f} s: each half needs "
                         f">= {MIN_WINDOW_SAMPLES} samples for the split fits")
    c1, v1 = _window(t[first], z[first], prior_mean)
    c2, v2 = _window(t[~first], z[~first], prior_mean)
    return SplitDrift(c2 - c1, v1 + v2, span)


def leave_one_out_walk_rates(drifts: Sequence[SplitDrift]) -> list[tuple[float, float]]:
    """Per flight j, (q_ed, q_k) [1/s] from the other flights' split drifts (see above)."""
    if len(drifts) < 3:
        raise InputError(f"{len(drifts)} flights: the walk rate's variance needs >= 2 others")
    delta = np.array([d.delta for d in drifts])
    var = np.array([d.variance for d in drifts])
    span = np.array([d.span for d in drifts])
    out = []
    for j in range(len(drifts)):
        keep = np.arange(len(drifts)) != j
        excess = np.var(delta[keep], axis=0, ddof=1) - np.mean(var[keep], axis=0)
        q = np.maximum(excess, 0.0) / (np.mean(span[keep]) / 3.0)
        out.append((float(q[0]), float(q[1])))
    return out


def leave_one_out_drift_rates(drifts: Sequence[SplitDrift]) -> list[tuple[float, float, float]]:
    """Per flight j, the class's systematic change of (e_d, k) along a flight from the other
    flights: (ė_d, k̇) [1/s] = mean over i ≠ j of Δ_i / (T_i/2) (the two windows' centres are
    T_i/2 apart), and the other flights' mean T/2 [s], the time at which a whole-flight fit's
    constant coefficient is taken to hold (the middle of the flight)."""
    if len(drifts) < 2:
        raise InputError(f"{len(drifts)} flights: the drift rate needs >= 1 other flight")
    rate = np.array([d.delta / (d.span / 2) for d in drifts])
    half = np.array([d.span / 2 for d in drifts])
    out = []
    for j in range(len(drifts)):
        keep = np.arange(len(drifts)) != j
        r = rate[keep].mean(axis=0)
        out.append((float(r[0]), float(r[1]), float(half[keep].mean())))
    return out
