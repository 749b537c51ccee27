"""The scene of one planning cycle of `wambat.planning.Planner` on the demo's throw.

The throw and its estimate are the demo's (`wambat.sim.demo`: aimed at the batting point,
rendered, detected and estimated frame by frame up to the plan time, the same random
generator for the same seed); the plan is the planner's (Algorithm 1, Sections 4-7), from the
arm at rest in the ready pose at the estimate's time t0, switching in at t_a = t0 + τ_p. The
incoming flight drawn is the estimator's prediction from t0 to the plan's t* with its σ.
"""

from __future__ import annotations

import numpy as np

from wambat.viewer.adapters import NoSwing, incoming_from_estimator, place_target, scene_from_plan
from wambat.viewer.scene import SwingScene

__all__ = ["scene_from_planner"]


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
        return NoSwing(f"the planner found no swing: {result.reason.value}"
                       + (f" ({result.detail})" if result.detail else ""))
    incoming = incoming_from_estimator(seen["estimator"], t0, float(result.t_star))
    return scene_from_plan(result, arm, obj, appearance(obj), placed, incoming,
                           source=f"planner ({result.mode} mode) on the demo's throw "
                                  f"(seed {s.seed})")
