"""What the simulated arm's 500 Hz controller tracks: the rest pose, the running swing, and
the follow-through after the batting time t*.

The planner's swing (an `ArmTrajectory`-like value: `sample(t)`, `t_start` = t_a, `t_end` =
t*) ends at the batting state (φ*, ω*, α*). A real arm does not stop dead at t*: the
controller's reference keeps going along the arm's one follow-through law,
`wambat.trajectory.follow_through` (the one the link's arm side runs, `wambat.link.segment`):
each joint's time-optimal jerk-limited stop from (φ*, ω*, α*) to rest within its acceleration
and jerk limits (`config/arm.toml`), continuous in angle, velocity and acceleration at t*,
then a hold where it stopped. An object that arrives a few ms late meets a bat whose velocity
has changed by at most |α*| s + J s²/2 (s the delay).

Before, the reference jumped to the batting pose at rest at t* (all 24 torque-saturation and
tracking failures of the 200-throw ball campaign, seed 14, were objects arriving 2-6 ms after
t*, braked by the PD's velocity term at the torque limit); then it coasted 10 ms at ω* and
braked at the acceleration limits, an acceleration step the feed-forward followed, never
checked against the jerk limits or the joint stops.

The torque is held over each 2 ms tick, so its feed-forward is taken at the middle of the part
of the tick that lies on the swing (`feedforward_time`): at mid-tick, and for the tick that
holds t* at the middle of [t, t*], so the bat meets t* with the swing's acceleration rather
than the follow-through's.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from wambat.sim.arm import JointReference
from wambat.trajectory.follow_through import JointStop

__all__ = ["feedforward_time", "follow_through", "switch_time", "swing_reference"]


def switch_time(arrival: float, trajectory: Any) -> float:
    """When a plan's trajectory takes over [s]: its image's arrival, but never before the
    trajectory's own start t_a = t0 + τ_p (an image that arrives sooner than the planner's
    τ_p, e.g. with the latency switched off, waits; the reference is never sampled before
    t_a, where `ArmTrajectory.sample` would clip to the state at t_a: a jump ahead of
    τ_p·ω, 6.5 mrad at 2 rad/s)."""
    return max(float(arrival), float(trajectory.t_start))


def follow_through(s: float, angle: np.ndarray, velocity: np.ndarray,
                   acceleration: np.ndarray, limits: Sequence[Any]) -> JointReference:
    """The reference s [s] after t* from the batting state angle, velocity, acceleration
    (2,) each [rad, rad/s, rad/s²]: each joint's stop of the follow-through law within its
    `limits` (per joint, `JointLimits`), then at rest."""
    out = [JointStop.of(float(angle[k]), float(velocity[k]), float(acceleration[k]),
                        limits[k]).state_at(float(s)) for k in range(2)]
    return JointReference(np.array([o[0] for o in out]), np.array([o[1] for o in out]),
                          np.array([o[2] for o in out]))


def swing_reference(t: float, swing: Any, hold: np.ndarray,
                    limits: Sequence[Any]) -> JointReference:
    """The controller's reference at t [s]: `hold` (2,) [rad] at rest without a swing; the
    swing on [t_start, t*]; its follow-through after t* (limits: per joint `JointLimits`,
    whose acceleration and jerk ranges the stop keeps within)."""
    if swing is None:
        return JointReference(np.asarray(hold, dtype=float))
    if t <= swing.t_end:
        q, qd, qdd = swing.sample(np.array(t))
        return JointReference(np.asarray(q), np.asarray(qd), np.asarray(qdd))
    q, qd, qdd = swing.sample(np.array(swing.t_end))
    return follow_through(t - swing.t_end, np.asarray(q), np.asarray(qd), np.asarray(qdd),
                          limits)


def feedforward_time(t: float, period: float, swing: Any) -> float:
    """When to evaluate the feed-forward of the tick [t, t + period] [s]: the middle of its part
    on the swing (mid-tick; for the tick that holds t*, the middle of [t, t*])."""
    if swing is not None and t < swing.t_end < t + period:
        return 0.5 * (t + swing.t_end)
    return t + 0.5 * period
