"""The object's rotation under a spin that decays at a constant rate: ω̇_o = −λ ω_o.

The paper holds the spin constant between the estimate and the batting time (Algorithm 1,
line 10: θ_o(t*) = θ_o + ω_o Δt). A thrown body's spin is damped by the air; with a decay
rate λ [1/s] (λ = 1/τ of ω_o(t) = ω_o(0) e^{−t/τ}) the rotation after Δt is the closed form

    ω_o(Δt) = ω_o e^{−λΔt}                                   (the solution of ω̇ = −λω)
    θ_o(Δt) = θ_o + ω_o (1 − e^{−λΔt}) / λ                   (its integral, θ̇ = ω)

and the mean spin over [0, Δt], which the flight prediction uses in the Magnus term of
eq. (35) (exact for the velocity change while v⊥ stays constant), is

    ω̄ = ω_o (1 − e^{−λΔt}) / (λΔt).

λ = 0 is the paper's constant spin, returned by the same arithmetic as before (θ_o + ω_o Δt,
ω_o, ω_o; no division): a zero decay reproduces the constant-spin prediction bit for bit.
1 − e^{−x} is computed as −expm1(−x) so a tiny λ loses no digits. A negative λ (a spin that
grows) is allowed by the formulas. Units: rad, rad/s, 1/s, s.
"""

from __future__ import annotations

import math

__all__ = ["decayed_rotation", "mean_spin"]


def _integral(rate: float, dt: float) -> float:
    """∫₀^Δt e^{−λs} ds = (1 − e^{−λΔt}) / λ [s] for λ ≠ 0."""
    return -math.expm1(-rate * dt) / rate


def decayed_rotation(theta: float, omega: float, rate: float, dt: float) -> tuple[float, float]:
    """(θ_o, ω_o) [rad, rad/s] Δt [s] after (theta, omega) under ω̇ = −rate·ω (rate [1/s])."""
    if rate == 0.0:
        return theta + omega * dt, omega                    # Algorithm 1 line 10
    return theta + omega * _integral(rate, dt), omega * math.exp(-rate * dt)


def mean_spin(omega: float, rate: float, dt: float) -> float:
    """ω̄ = (1/Δt) ∫₀^Δt ω_o(s) ds [rad/s]: ω_o when rate = 0 or Δt = 0."""
    if rate == 0.0 or dt == 0.0:
        return omega
    return omega * _integral(rate, dt) / dt
