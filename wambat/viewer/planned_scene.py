"""The scene of one planning cycle of `wambat.planning.Planner` (Algorithm 1, Sections 4-7).

Two scenarios, as `wambat plan` and `wambat demo` take them:

- `scene_from_state`: the object's state given at t0 (`ObjectState`, `wambat plan --state`);
  the incoming flight drawn is the planner's own prediction from t0 to t* (its incoming
  predictor), without uncertainty unless the state carries a covariance (not drawn then).
- `scene_from_planner`: the demo's throw (`wambat.sim.demo`: aimed at the batting point,
  rendered, detected and estimated frame by frame up to the plan time, the same random
  generator for the same seed), planned from the estimate at its time t0; the incoming flight
  is the estimator's prediction from t0 to t* with its σ.

Both plan from the arm state at t0 (default: at rest in the ready pose), switching in at
t_a = t0 + τ_p.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from wambat.viewer.adapters import (
    NoSwing,
    incoming_from_estimator,
    place_target,
    scene_from_plan,
)
from wambat.viewer.scene import KNOT, FlightPath, SwingScene, TargetPlacement

__all__ = ["READY_POSE", "scene_from_planner", "scene_from_state"]

READY_POSE = (0.0, 1.6)   # [rad] the demo's ready pose, the arm at rest before the swing


def _no_swing(result) -> NoSwing:
    return NoSwing(f"the planner found no swing: {result.reason.value}"
                   + (f" ({result.detail})" if result.detail else ""))


def _source(result, what: str) -> str:
    return f"planner ({result.mode} mode) on {what}"


def scene_from_state(config: Any, state: Any, placed: TargetPlacement,
                     arm_state: Any | None = None) -> SwingScene | NoSwing:
    """One cycle from the object's `state` (`wambat.planning.ObjectState`) at state.t.

    config: `wambat.planning.PlannerConfig` whose target point is `placed.point`; arm_state:
    `ArmState` at state.t (default: at rest in the ready pose). Returns `NoSwing` with the
    planner's reason when it finds no plan.
    """
    from wambat.perception.appearance import appearance
    from wambat.planning import ArmState, NoPlan, Planner

    planner = Planner(config)
    t0 = float(state.t)
    arm_state = arm_state or ArmState(t=t0, angle=np.array(READY_POSE))
    result = planner.plan(state, arm_state, t0)
    if isinstance(result, NoPlan):
        return _no_swing(result)
    times = np.append(np.arange(t0, result.t_star, KNOT), result.t_star)
    path = np.array([planner.predict(state, float(t)).position for t in times])
    incoming = FlightPath(times, path, label="predicted incoming flight (given state)")
    return scene_from_plan(result, config.arm, config.obj, appearance(config.obj), placed,
                           incoming, source=_source(result, f"the state given at t0 = {t0} s"))


def scene_from_planner(settings=None, planner_settings=None) -> SwingScene | NoSwing:
    """Plan one swing with the planner on the demo's throw (`DemoSettings`, default the demo's).

    planner_settings: `wambat.planning.PlannerSettings` (default: its defaults). Returns
    `NoSwing` with the planner's reason when the cycle finds no plan.
    """
    from wambat.config import load_object
    from wambat.model.arm import load_arm
    from wambat.perception.appearance import appearance
    from wambat.planning import ArmState, NoPlan, Planner, PlannerConfig
    from wambat.sim import demo

    s = settings or demo.DemoSettings()
    obj, arm = load_object(s.object_name), load_arm()
    placed = place_target(s.target, s.target_x)
    rng = np.random.default_rng(s.seed)
    p0, v0 = demo._aim(obj, s)
    seen = demo._perceive(obj, s, p0, v0, rng, progress_enabled=False)
    t0 = float(seen["t"][-1])
    config = PlannerConfig.load(s.object_name, s.target, placed.x, planner_settings, arm=arm)
    result = Planner(config).plan(seen["estimate"], ArmState(t=t0, angle=np.array(s.ready_pose)),
                                  t0)
    if isinstance(result, NoPlan):
        return _no_swing(result)
    incoming = incoming_from_estimator(seen["estimator"], t0, float(result.t_star))
    return scene_from_plan(result, arm, obj, appearance(obj), placed, incoming,
                           source=_source(result, f"the demo's throw (seed {s.seed})"))
