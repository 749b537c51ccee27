"""The swing after t*: a smooth stop of each joint, drawn so that the swing is seen to its end.

The paper plans the swing to the batting state ξ = (φ, ω) at t* (Section 5.3, eq. (60)-(64))
and says nothing of the motion after it. The viewer shows one: each joint's velocity follows a
cubic Hermite curve from (ω*, ψ*) at t* to rest (0, 0) after a time T, the shortest of a
grid of durations whose peak deceleration stays within the joint's acceleration range Ψ, so
angle, velocity and acceleration stay continuous at t*. It is an illustration for the
preview, not a trajectory the arm link is sent.
"""

from __future__ import annotations

import numpy as np

from wambat.config import JointLimits
from wambat.errors import InputError
from wambat.validate import finite

__all__ = ["StopMotion", "stop_motion"]

_DURATIONS = np.linspace(0.02, 2.0, 199)  # [s] candidate stop durations, 10 ms apart
_CHECK = np.linspace(0.0, 1.0, 201)       # normalized times where the deceleration is checked
_TOL = 1e-9                               # [rad/s²] a planned ψ* on Ψ's bound by round-off


def _h(u: np.ndarray) -> tuple[np.ndarray, ...]:
    """Hermite basis h00, h10 (values), their integrals from 0 and their derivatives in u."""
    h00, h10 = 2 * u**3 - 3 * u**2 + 1, u**3 - 2 * u**2 + u
    i00, i10 = u - u**3 + u**4 / 2, u**2 / 2 - 2 * u**3 / 3 + u**4 / 4
    d00, d10 = 6 * u**2 - 6 * u, 3 * u**2 - 4 * u + 1
    return h00, h10, i00, i10, d00, d10


class StopMotion:
    """One joint's stop from (φ*, ω*, ψ*) at s = 0 to rest at s = duration [s]."""

    def __init__(self, angle: float, velocity: float, acceleration: float, duration: float):
        self.angle, self.velocity = finite("angle", angle), finite("velocity", velocity)
        self.acceleration = finite("acceleration", acceleration)
        self.duration = finite("duration", duration)

    def sample(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(angle [rad], velocity [rad/s], acceleration [rad/s²]) at s ≥ 0 (held after the stop)."""
        T = self.duration
        u = np.clip(np.asarray(s, dtype=float) / T, 0.0, 1.0)
        h00, h10, i00, i10, d00, d10 = _h(u)
        w, a = self.velocity, self.acceleration
        angle = self.angle + T * (w * i00 + T * a * i10)
        velocity = w * h00 + T * a * h10
        accel = np.where(u < 1.0, (w * d00 + T * a * d10) / T, 0.0)
        return angle, velocity, accel


def stop_motion(angle: float, velocity: float, acceleration: float,
                limits: JointLimits) -> StopMotion:
    """The shortest stop (over a 10 ms grid of durations) within the acceleration range Ψ.

    Raises InputError naming the state when no duration up to 2 s keeps within Ψ (an
    acceleration at t* outside Ψ).
    """
    lo, hi = limits.acceleration
    _, _, _, _, d00, d10 = _h(_CHECK)
    for T in _DURATIONS:
        accel = (velocity * d00 + T * acceleration * d10) / T
        if accel.min() >= lo - _TOL and accel.max() <= hi + _TOL:
            return StopMotion(angle, velocity, acceleration, float(T))
    raise InputError(f"no stop within {_DURATIONS[-1]} s keeps the acceleration in {lo, hi} "
                     f"from velocity = {velocity!r}, acceleration = {acceleration!r}")
