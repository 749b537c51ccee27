"""Algorithm 1's outer loop (Section 7): one `Planner` cycle per frame, the running
trajectories kept between cycles.

`Replanner(planner, rest)` holds what persists from frame to frame: the trajectories the arm
is following (line 18: a plan switches in at its t_a; line 20: on a `NoPlan` they are kept).
`cycle(estimate, t0)` reads the arm's state at t0 from them (or the rest pose before the
first plan), runs one cycle and adopts a new plan. `finished(t)` says the loop is over: the
running plan's batting time has come (batting happens — what follows is the simulator's or
the arm's business).

`Replanner(planner, rest, fallbacks)`: fallback planners aiming at other points inside the
target (`wambat.planning.aim`), tried in order only when the centre's cycle ends
`NoPlan(NO_TASK)`; none (the default) is Algorithm 1 as it was.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from wambat.planning.aim import AimingPlanner
from wambat.planning.planner import Planner
from wambat.planning.types import ArmState, ArmTrajectory, NoPlan, Plan

__all__ = ["Replanner"]


class Replanner:
    """The state of Algorithm 1 between frames for one flight."""

    def __init__(self, planner: Planner, rest: np.ndarray | tuple[float, float],
                 fallbacks: Sequence[Planner] = ()):
        self.planner = planner
        self.aiming = AimingPlanner(planner, fallbacks) if fallbacks else None
        self.rest = np.array(rest, dtype=float)
        self.running: ArmTrajectory | None = None
        self.history: list[Plan | NoPlan] = []

    def arm_at(self, t: float) -> ArmState:
        """The arm's state at t: on the running trajectories, else at rest."""
        if self.running is None or t < self.running.t_start:
            angle = self.rest if self.running is None else self.running.sample(
                np.array(self.running.t_start))[0]
            return ArmState(t=t, angle=np.array(angle), running=self.running)
        q, qd, qdd = self.running.sample(np.array(t))
        return ArmState(t=t, angle=q, velocity=qd, acceleration=qdd, running=self.running)

    def cycle(self, estimate: Any, t0: float) -> Plan | NoPlan:
        """One frame: plan from the estimate at t0; a plan replaces the running trajectories."""
        planner = self.planner if self.aiming is None else self.aiming
        result = planner.plan(estimate, self.arm_at(t0), t0)
        if isinstance(result, Plan):
            self.running = result.trajectory
        self.history.append(result)
        return result

    def finished(self, t: float) -> bool:
        """True once the running plan's batting time t* has been reached."""
        return self.running is not None and t >= self.running.t_end
