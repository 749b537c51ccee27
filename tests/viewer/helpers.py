"""A swing scene built without perception or search, for the viewer's fast tests.

The batting state is the demo's plan for its seed 7 (φ, ω at t* = 0.75 s from the ready pose
(0, 1.6) at t_a = 0.20325 s), the trajectories the paper's quartics (59); the incoming flight
a drag-free parabola through the contact, the outgoing one integrated by the adapter.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wambat.config import load_object
from wambat.perception.appearance import appearance
from wambat.planning.types import ArmTrajectory, PredictedObject
from wambat.trajectory import StartState, Terminal
from wambat.trajectory.quartic.generator import plan as quartic_plan
from wambat.viewer.adapters import place_target, scene_from_plan
from wambat.viewer.scene import FlightPath, SwingScene

T_A, T_STAR = 0.20325, 0.75
PHI, OMEGA = np.array([-0.00290344, 2.17862754]), np.array([-0.55787351, -3.0])
READY = (0.0, 1.6)
SIDE, OFFSET_A = 1, -0.06768400408965447
GRAVITY = 9.81


@dataclass(frozen=True)
class PlanDouble:
    """Test double of `wambat.planning.Plan`: the fields `scene_from_plan` reads."""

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


def synthetic_plan(arm):
    """A `PlanDouble` to the demo's batting state and the incoming flight."""
    joints = tuple(quartic_plan(StartState(angle=READY[k]), Terminal(PHI[k], OMEGA[k]),
                                T_STAR - T_A, arm.limits[k]) for k in range(2))
    contact = arm.contact_point(PHI, OFFSET_A, SIDE, offset=arm.face_offset)
    normal = arm.normal(PHI, SIDE)
    radius = load_object("pingpong").geometry["diameter"] / 2
    centre = contact + radius * normal
    v_star = np.array([-5.5, -1.5])
    t = np.linspace(0.197, T_STAR, 60)
    s = t - T_STAR
    path = centre + s[:, None] * v_star + 0.5 * GRAVITY * np.outer(s**2, [0.0, -1.0])
    incoming = FlightPath(t, path, np.full_like(path, 2e-3), label="parabola")
    plan = PlanDouble(t_star=T_STAR, phi=PHI, omega=OMEGA, side=SIDE, contact_point=contact,
                       normal=normal,
                       object_at_t_star=PredictedObject(T_STAR, centre, v_star, 0.0, 0.0),
                       velocity_after=np.array([4.7, 3.9]), spin_after=0.0,
                       trajectory=ArmTrajectory(T_A, T_STAR, joints, generator="quartic"))
    return plan, incoming


def synthetic_scene(arm) -> SwingScene:
    obj = load_object("pingpong")
    plan, incoming = synthetic_plan(arm)
    return scene_from_plan(plan, arm, obj, appearance(obj), place_target("board", 2.5),
                           incoming, source="synthetic test swing")
