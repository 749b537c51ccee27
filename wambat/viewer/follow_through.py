"""The swing after t*, drawn so that the swing is seen to its end: the arm's follow-through law.

The paper plans the swing to the batting state ξ = (φ, ω) at t* (Section 5.3, eq. (60)-(64))
and says nothing of the motion after it. The viewer draws the arm's own: each joint's
time-optimal jerk-limited stop from (φ*, ω*, ψ*) at t* to rest within its acceleration and
jerk limits (`wambat.trajectory.follow_through`, the law the link's arm side and the simulated
arm run), so angle, velocity and acceleration stay continuous at t* and the picture is the
motion the arm makes.
"""

from __future__ import annotations

import numpy as np

from wambat.config import JointLimits
from wambat.errors import InputError
from wambat.trajectory.follow_through import JointStop, stop_reasons
from wambat.validate import finite

__all__ = ["MIN_SHOWN", "StopMotion", "stop_motion"]

MIN_SHOWN = 0.02   # [s] drawn after t* at least, even when the joint is at rest there


class StopMotion:
    """One joint's stop from (φ*, ω*, ψ*) at s = 0 (`stop`, the law's), drawn for `duration`
    = max(the stop's duration, MIN_SHOWN) [s]."""

    def __init__(self, stop: JointStop):
        self.stop = stop
        self.duration = max(stop.duration, MIN_SHOWN)

    def sample(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(angle [rad], velocity [rad/s], acceleration [rad/s²]) at s ≥ 0 (held after the stop)."""
        return self.stop.sample(np.asarray(s, dtype=float))


def stop_motion(angle: float, velocity: float, acceleration: float,
                limits: JointLimits) -> StopMotion:
    """The follow-through law's stop of one joint within `limits`.

    Raises InputError naming the state when its acceleration lies outside Ψ (no stop within
    the limits can start from it).
    """
    angle, velocity = finite("angle", angle), finite("velocity", velocity)
    acceleration = finite("acceleration", acceleration)
    code, _ = stop_reasons(angle, velocity, acceleration, limits,
                           angle_range=(-np.inf, np.inf))
    if int(code) == 1:
        raise InputError(f"no stop keeps the acceleration in {limits.acceleration} from "
                         f"velocity = {velocity!r}, acceleration = {acceleration!r}")
    return StopMotion(JointStop.of(angle, velocity, acceleration, limits))
