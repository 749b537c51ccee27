"""The scene of the demo's throw (`wambat.sim.demo`), the preview's source until the planner's.

The demo has no typed result of its plan (its `run_demo` returns a JSON summary), so this
module repeats its steps with its own functions and settings, which gives the same plan for
the same seed: the throw aimed at the batting point (`_aim`), the frames rendered, detected
and estimated up to the plan time (`_perceive`, with the demo's random generator), the
prediction at t*, the grid search and ω1 bisection (`_plan`), the quartic swing from the ready
pose (Section 5.3, (59)) and the rigid-arm strike the plan predicted (`_strike`). A hook in the
demo that returns its plan as a typed value would replace these private calls.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wambat.planning.types import ArmTrajectory, PredictedObject
from wambat.viewer.adapters import (
    NoSwing,
    incoming_from_estimator,
    place_target,
    scene_from_plan,
)
from wambat.viewer.scene import SwingScene

__all__ = ["DemoBatting", "scene_from_demo"]


@dataclass(frozen=True)
class DemoBatting:
    """The demo's plan in the fields the viewer reads of a planner's `Plan` (its types)."""

    t_star: float
    phi: np.ndarray
    omega: np.ndarray
    side: int
    contact_point: np.ndarray
    normal: np.ndarray
    object_at_t_star: PredictedObject
    velocity_after: np.ndarray
    spin_after: float
    trajectory: ArmTrajectory


def scene_from_demo(settings=None) -> SwingScene | NoSwing:
    """The demo's throw and plan (`DemoSettings`, default the demo's) as a `SwingScene`."""
    from wambat.config import load_camera, load_object
    from wambat.model.arm import load_arm
    from wambat.perception.appearance import appearance
    from wambat.sim import demo
    from wambat.trajectory import StartState, Terminal
    from wambat.trajectory.quartic.generator import plan as quartic_plan

    s = settings or demo.DemoSettings()
    obj, arm, cam = load_object(s.object_name), load_arm(), load_camera()
    placed = place_target(s.target, s.target_x)
    rng = np.random.default_rng(s.seed)
    p0, v0 = demo._aim(obj, s)
    seen = demo._perceive(obj, s, p0, v0, rng, progress_enabled=False)
    t_a = s.plan_time + cam.tau_p
    tau = s.batting_time - t_a
    est = seen["estimator"]
    pred = est.predict(s.batting_time)
    plan = demo._plan(arm, obj, s, pred.position, pred.velocity, placed.point, tau)
    if not plan["found"]:
        return NoSwing(f"the demo found no swing: {plan['why']}")
    joints = tuple(quartic_plan(StartState(angle=s.ready_pose[k]),
                                Terminal(plan["phi"][k], plan["omega"][k]), tau, arm.limits[k])
                   for k in range(2))
    hit = demo._strike(arm, obj, plan["phi"], plan["omega"], plan["a"], plan["side"],
                       plan["n"], pred.velocity, finite_arm=False)
    batting = DemoBatting(
        t_star=s.batting_time, phi=plan["phi"], omega=plan["omega"], side=plan["side"],
        contact_point=arm.contact_point(plan["phi"], plan["a"], plan["side"],
                                        offset=arm.face_offset),
        normal=plan["n"],
        object_at_t_star=PredictedObject(s.batting_time, pred.position, pred.velocity,
                                         _finite(pred.theta), _finite(pred.omega)),
        velocity_after=np.asarray(hit.v, float), spin_after=float(np.asarray(hit.omega)),
        trajectory=ArmTrajectory(t_a, s.batting_time, joints, generator="quartic"))
    incoming = incoming_from_estimator(est, float(seen["t"][-1]), s.batting_time)
    return scene_from_plan(batting, arm, obj, appearance(obj), placed, incoming,
                           source=f"demo throw (seed {s.seed})")


def _finite(x: float) -> float:
    """A ball's spin is not tracked (NaN): drawn as 0."""
    x = float(x)
    return x if np.isfinite(x) else 0.0
