"""Time-correlated measurement noise in the flight EKF: AR(1) by measurement differencing.

The measured flights' residuals are correlated from one frame to the next (issue 17; lag-one
autocorrelation up to 0.33 along the track). Model: the position noise of coordinate c is
n_c(t) = σ_c(t) ε_c(t) with ε_c a stationary Gauss–Markov process of unit variance and
correlation time τ_c, so that between two samples Δt apart ε_k = ρ ε_{k−1} + w_k,
ρ = exp(−Δt/τ_c), Var w_k = 1 − ρ². With s = ρ σ_k / σ_{k−1} the differenced measurement

    z̃_k = z_k − s z_{k−1} = p_k − s p_{k−1}(x_k) + σ_k w_k,   R̃ = diag(σ_k² (1 − ρ²))

has white noise (Bryson and Henrikson's measurement differencing). With no process noise the
previous position is a function of the current state, p_{k−1}(x_k) = p_k − Δt v_k +
½Δt² a(v_k) + O(Δt³) (the acceleration of eq. (35); the O(Δt³) term is ≈ 2 µm at 179 fps), so
the EKF corrects x_k with h(x) = p − s p_{k−1}(x) and its Jacobian. The first sample of a track
(or the first after a restart) is used as it is: its noise is the stationary ε.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wambat.model.flight import GRAVITY, acceleration, acceleration_jacobian

__all__ = ["PreviousSample", "differenced", "leave_one_out_correlation_times"]

CORRELATION_WINDOW = 0.25  # [s] after the first sample: the part of the flight the chain uses


@dataclass(frozen=True)
class PreviousSample:
    """The last sample the filter used: time [s], position (2,) [m], variance (r_x, r_y) [m²]."""

    t: float
    z: np.ndarray
    r: tuple[float, float]


def differenced(x: np.ndarray, t: float, z: np.ndarray, r: tuple[float, float],
                prev: PreviousSample, tau: tuple[float, float], omega: float, e_d: float,
                e_m: float, g: float = GRAVITY
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(z̃ (2,), h(x) (2,), H = ∂h/∂x (2, n), R̃ (2, 2)) of the differenced measurement.

    x: the propagated state at t, (4,) or (6,) with (e_d, e_m) (then those are used); z, r:
    this sample and its variance per coordinate; tau: (τ_x, τ_y) [s], 0 for white noise in
    that coordinate; omega [rad/s].
    """
    n = x.shape[0]
    if n == 6:
        e_d, e_m = float(x[4]), float(x[5])
    dt = t - prev.t
    rho = np.array([math.exp(-dt / tc) if tc > 0.0 else 0.0 for tc in tau])
    s = rho * np.sqrt(np.array(r) / np.array(prev.r))
    v = x[2:4]
    a = acceleration(v, omega, e_d, e_m, g)
    p_prev = x[:2] - dt * v + 0.5 * dt * dt * a
    H = np.zeros((2, n))
    H[:, :2] = np.diag(1.0 - s)
    H[:, 2:4] = s[:, None] * (dt * np.eye(2) - 0.5 * dt * dt * acceleration_jacobian(
        v, omega, e_d, e_m))
    if n == 6:
        speed = math.hypot(float(v[0]), float(v[1]))
        da = np.array([[-speed * v[0], -omega * v[1]], [-speed * v[1], omega * v[0]]])
        H[:, 4:6] = -0.5 * dt * dt * s[:, None] * da           # ∂a/∂(e_d, e_m) of (35)
    return (z - s * prev.z, x[:2] - s * p_prev, H,
            np.diag(np.array(r) * (1.0 - rho * rho)))


def leave_one_out_correlation_times(times: list[np.ndarray], residuals: list[np.ndarray],
                                    window: float = CORRELATION_WINDOW
                                    ) -> list[tuple[float, float]]:
    """Per flight j, (τ_x, τ_y) [s] from the other flights alone.

    times: per flight (n_i,) [s from its first sample]; residuals: (n_i, 2) [m] about its own
    fit. For each flight i ≠ j its residual minus the median residual of the flights other
    than i and j at its times (the class's systematic part, as the chain's template), over
    t ≤ window; the lag-one correlation ρ_c of consecutive samples pooled over those flights;
    τ_c = −Δt / ln ρ_c (Δt the median sample interval), 0 when ρ_c ≤ 0.
    """
    n = len(times)
    early = [t <= window for t in times]
    # on[i][k]: flight k's residual at flight i's early times (NaN outside flight k's span)
    on = [np.stack([np.stack([np.interp(times[i][early[i]], times[k], residuals[k][:, c],
                                        left=np.nan, right=np.nan) for c in range(2)], axis=1)
                    for k in range(n)]) for i in range(n)]
    dt = float(np.median(np.concatenate([np.diff(t) for t in times])))
    out = []
    for j in range(n):
        num, den0, den1 = np.zeros(2), np.zeros(2), np.zeros(2)
        for i in range(n):
            if i == j:
                continue
            keep = [k for k in range(n) if k not in (i, j)]
            r = residuals[i][early[i]]
            if keep:
                block = on[i][keep]
                seen = np.isfinite(block).any(axis=0)
                med = np.zeros_like(r)
                med[seen] = np.nanmedian(block[:, seen], axis=0)
                r = r - med
            num += np.sum(r[1:] * r[:-1], axis=0)
            den0 += np.sum(r[1:] ** 2, axis=0)
            den1 += np.sum(r[:-1] ** 2, axis=0)
        rho = num / np.sqrt(den0 * den1)
        tx, ty = (float(-dt / math.log(x)) if 0.0 < x < 1.0 else 0.0 for x in rho)
        out.append((tx, ty))
    return out
