"""Aim points inside the target, and a planner that falls back to them (issue 14, session 9).

The planner's task constraint (53) sends the object through one point d, the target's centre,
to 1 mm (`planner.MAX_MISS`). A target has an extent: when no reachable, stoppable state
sends the object through d, another point inside the target may still be reachable.
`aim_points(target, d, fraction)` gives those points along the direction the target's judge
reads (`wambat.sim.targets`), nearest first:

- board, pins: d_y ± f·height/2 — the crossing of the plane x = d_x, at another height (the
  board's judge reads the height there; a pin spans d_y ± height/2);
- net: d_x ± f·opening/2 at the height d_y — the planner's crossing of the plane x = d'_x at
  height d_y is where the flight crosses the opening's height, which the net's judge reads
  (as for the centre, (53) does not say the crossing is downwards);
- rings: d_x ± f·(the smallest radius) on the floor's height.

`AimingPlanner(centre, fallbacks)` plans with the centre's planner first; only when that
cycle's result is `NoPlan(NO_TASK)` does it try the fallbacks in order, and returns the first
`Plan` (which carries its own aim point in `Plan.target`), else the centre's `NoPlan`. Every
cycle starts again at the centre. Each planner keeps its own tables.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from wambat.config import Target
from wambat.errors import InputError
from wambat.planning.planner import Planner
from wambat.planning.types import ArmState, NoPlan, Plan, Reason

__all__ = ["AimingPlanner", "aim_points"]


def _half_extent(target: Target) -> tuple[int, float]:
    """The axis (0: x, 1: y) the target's judge reads and its half-extent there [m]."""
    size = target.size
    if target.kind in ("board", "pins"):
        return 1, 0.5 * float(size["height"])
    if target.kind == "net":
        return 0, 0.5 * float(size["opening"])
    if target.kind == "rings":
        return 0, min(float(r) for r in size["radii"])
    raise InputError(f"target kind = {target.kind!r} must be one of board, pins, net, rings")


def aim_points(target: Target, centre: np.ndarray | Sequence[float],
               fraction: float) -> tuple[np.ndarray, ...]:
    """The fallback aim points (2,) [m] inside `target` placed at `centre` = d, nearest first.

    fraction: f in (0, 1], the offset as a fraction of the half-extent the judge reads (see the
    module docstring); 0 gives none (the centre alone). Returns (d + f·h·e, d − f·h·e), e the
    unit vector of that axis, h the half-extent.
    """
    f = float(fraction)
    if not (math.isfinite(f) and 0.0 <= f <= 1.0):
        raise InputError(f"aim fraction = {fraction!r} must be in [0, 1] (0: the centre only)")
    d = np.asarray(centre, dtype=float)
    if d.shape != (2,) or not np.all(np.isfinite(d)):
        raise InputError(f"aim centre = {centre!r} must be two finite coordinates [m]")
    axis, half = _half_extent(target)
    if f == 0.0:
        return ()
    step = np.zeros(2)
    step[axis] = f * half
    return d + step, d - step


class AimingPlanner:
    """The centre's planner and its fallbacks, with the `Planner.plan` interface."""

    def __init__(self, centre: Planner, fallbacks: Sequence[Planner] = ()):
        self.centre = centre
        self.fallbacks = tuple(fallbacks)
        self.fallback_plans = 0     # cycles whose plan came from a fallback

    @property
    def config(self) -> Any:
        """The centre planner's configuration (its settings, τ_p)."""
        return self.centre.config

    def plan(self, estimate: Any, arm_state: ArmState, t0: float) -> Plan | NoPlan:
        """The centre's plan; after its `NoPlan(NO_TASK)` only, the first fallback's plan."""
        result = self.centre.plan(estimate, arm_state, t0)
        if not (isinstance(result, NoPlan) and result.reason is Reason.NO_TASK):
            return result
        for planner in self.fallbacks:
            other = planner.plan(estimate, arm_state, t0)
            if isinstance(other, Plan):
                self.fallback_plans += 1
                return other
        return result
