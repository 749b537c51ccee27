"""What the simulated arm's 500 Hz controller tracks: the rest pose, the running swing, and
the follow-through after the batting time t*.

The planner's swing (an `ArmTrajectory`-like value: `sample(t)`, `t_start` = t_a, `t_end` =
t*) ends at the batting state (φ*, ω*, α*). A real arm does not stop dead at t*: the
controller's reference keeps going. Here it *follows through*:

- coast: for `FOLLOW_THROUGH_COAST` after t* each joint keeps its batting velocity,
  φ = φ* + ω* s, ω = ω*, α = 0 (s = t − t*), so an object that arrives a few ms late still
  meets the planned bat velocity;
- brake: each joint then decelerates to rest at its acceleration limit |Ψ_j|
  (`config/arm.toml`), φ = φ_c + ω* u − sgn(ω*) |Ψ| u²/2, and holds where it stopped.

The reference's angle and velocity are continuous at t*; its acceleration steps (α* → 0 →
−sgn(ω*)|Ψ|), which the feed-forward follows. The travel after t* is at most
|ω| T_c + ω²/(2|Ψ|): 0.18 rad on J1 (1.6 rad/s, 8 rad/s²), 0.26 rad on J2 (5 rad/s,
60 rad/s²); the simulated arm has no joint stops and this is not checked against the ranges.

Before, the reference jumped to the batting pose at rest at t*: for an object that arrived
2–6 ms after t* (all 24 torque-saturation and tracking failures of the 200-throw ball campaign,
seed 14), the PD's velocity term braked the bat at the torque limit before the strike.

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

__all__ = ["FOLLOW_THROUGH_COAST", "feedforward_time", "follow_through", "switch_time",
           "swing_reference"]

FOLLOW_THROUGH_COAST = 0.01   # [s] the batting velocity is held this long after t*


def switch_time(arrival: float, trajectory: Any) -> float:
    """When a plan's trajectory takes over [s]: its image's arrival, but never before the
    trajectory's own start t_a = t0 + τ_p (an image that arrives sooner than the planner's
    τ_p, e.g. with the latency switched off, waits; the reference is never sampled before
    t_a, where `ArmTrajectory.sample` would clip to the state at t_a: a jump ahead of
    τ_p·ω, 6.5 mrad at 2 rad/s)."""
    return max(float(arrival), float(trajectory.t_start))


def follow_through(s: float, angle: np.ndarray, velocity: np.ndarray,
                   deceleration: np.ndarray, coast: float = FOLLOW_THROUGH_COAST
                   ) -> JointReference:
    """The reference s ≥ 0 [s] after t* from the batting state angle, velocity (2,) [rad,
    rad/s]: coast for `coast` [s], then brake at deceleration (2,) [rad/s², > 0] to rest."""
    phi0 = np.asarray(angle, dtype=float)
    w0 = np.asarray(velocity, dtype=float)
    a = np.asarray(deceleration, dtype=float)
    if s <= coast:
        return JointReference(phi0 + w0 * s, w0, np.zeros(2))
    phi_c = phi0 + w0 * coast
    u = s - coast
    sign = np.sign(w0)
    t_stop = np.abs(w0) / a
    braking = u < t_stop
    u_b = np.minimum(u, t_stop)
    phi = phi_c + w0 * u_b - sign * a * u_b * u_b / 2.0
    omega = np.where(braking, w0 - sign * a * u_b, 0.0)
    alpha = np.where(braking, -sign * a, 0.0)
    return JointReference(phi, omega, alpha)


def swing_reference(t: float, swing: Any, hold: np.ndarray,
                    limits: Sequence[Any]) -> JointReference:
    """The controller's reference at t [s]: `hold` (2,) [rad] at rest without a swing; the
    swing on [t_start, t*]; its follow-through after t* (limits: per joint, `.acceleration`
    (lo, hi) [rad/s²] brakes it)."""
    if swing is None:
        return JointReference(np.asarray(hold, dtype=float))
    if t <= swing.t_end:
        q, qd, qdd = swing.sample(np.array(t))
        return JointReference(np.asarray(q), np.asarray(qd), np.asarray(qdd))
    q, qd, _ = swing.sample(np.array(swing.t_end))
    decel = np.array([min(-lim.acceleration[0], lim.acceleration[1]) for lim in limits])
    return follow_through(t - swing.t_end, np.asarray(q), np.asarray(qd), decel)


def feedforward_time(t: float, period: float, swing: Any) -> float:
    """When to evaluate the feed-forward of the tick [t, t + period] [s]: the middle of its part
    on the swing (mid-tick; for the tick that holds t*, the middle of [t, t*])."""
    if swing is not None and t < swing.t_end < t + period:
        return 0.5 * (t + swing.t_end)
    return t + 0.5 * period
