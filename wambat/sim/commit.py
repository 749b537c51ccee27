"""When the closed loop lets a plan start the swing from rest: not before the estimate knows the
object's angle at that plan's batting time (an experiment of docs/results.md, "Session 9: why
later cycles fail"; off by default).

The planner predicts the angle at t* = t0 + Δt from the estimate's (θ_o, ω_o, λ) by
`model.flight.spin_decay` (θ* = θ_o + ω_o I, I = (1 − e^{−λΔt})/λ). Early in a flight λ is
not resolved (σ_λ ≈ 0.6 1/s at 0.13 s of angles, docs/estimation.md), so θ* is uncertain by
up to a radian, and the first plan commits the arm to a swing aimed at the wrong face. Its
standard deviation to first order, the three inputs taken as independent (they come from one
quadratic fit, so this is an approximation, not the fit's exact covariance):

    σ*² = σ_θ² + (I σ_ω)² + (ω_o ∂I/∂λ σ_λ)²,
    ∂I/∂λ = Δt e^{−λΔt}/λ − (1 − e^{−λΔt})/λ²   (→ −Δt²/2 as λ → 0).

`may_commit` refuses the first plan (no swing running yet) while σ* exceeds the limit, unless
its batting time is at most a deadline away; the arm then stays at rest and a later cycle
plans again from rest. Objects without a tracked
spin (the ball: the planner drops its rotation) are never held back. Units: rad, rad/s, 1/s, s.
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["angle_sigma", "may_commit"]


def _spin_terms(rate: float, dt: float) -> tuple[float, float]:
    """(I, ∂I/∂λ) [s, s²] of I = ∫₀^Δt e^{−λs} ds at rate λ [1/s] over Δt [s]."""
    x = rate * dt
    if abs(x) < 1e-6:        # the series: I = Δt − λΔt²/2, ∂I/∂λ = −Δt²/2 + λΔt³/3
        return dt - 0.5 * rate * dt * dt, -0.5 * dt * dt + rate * dt**3 / 3.0
    e = math.exp(-x)
    integral = -math.expm1(-x) / rate
    return integral, dt * e / rate - integral / rate


def angle_sigma(estimate: Any, dt: float) -> float:
    """σ* [rad] of the angle predicted Δt [s] after the estimate (module docstring); the
    estimate needs theta_sigma, omega, omega_sigma, decay_rate and decay_rate_sigma (a NaN
    σ_λ, λ not estimated, counts as unknown: the result is NaN)."""
    integral, d_rate = _spin_terms(float(estimate.decay_rate), float(dt))
    terms = (float(estimate.theta_sigma), integral * float(estimate.omega_sigma),
             float(estimate.omega) * d_rate * float(estimate.decay_rate_sigma))
    return math.sqrt(sum(t * t for t in terms))


def may_commit(estimate: Any, dt: float, limit: float, spinning: bool,
               deadline: float = 0.0) -> bool:
    """Whether a plan for Δt [s] after the estimate may start the swing: always when `limit`
    is infinite (off), the object has no tracked spin or Δt ≤ `deadline` [s] (waiting longer
    would leave the swing from rest too little time), else when σ* ≤ limit [rad] (a NaN σ*
    never does)."""
    if math.isinf(limit) or not spinning or dt <= deadline:
        return True
    return bool(angle_sigma(estimate, dt) <= limit)
