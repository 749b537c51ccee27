"""Shared scenario helpers: a throw aimed at a batting point, the planner's inputs for it."""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares

from wambat.config import load_object
from wambat.model.flight import simulate_reference
from wambat.planning import ArmState, ObjectState, Planner, PlannerConfig, PlannerSettings

READY = np.array([0.0, 1.6])   # [rad] the demo's ready pose
FAST = {"contact_samples": 16, "omega2_samples": 16}   # coarse cells: keep the tests fast


def throw(object_name: str, launch=(3.9, 0.35), batting_point=(0.30, 0.40),
          batting_time: float = 0.75, omega: float = 0.0):
    """Launch velocity of a throw from `launch` reaching `batting_point` at `batting_time`."""
    obj = load_object(object_name)
    p0, target = np.array(launch), np.array(batting_point)

    def miss(v0):
        p, _ = simulate_reference(p0, v0, omega, obj.e_d, obj.e_m, np.array([batting_time]))
        return p[-1] - target

    guess = (target - p0) / batting_time + np.array([0.0, 0.5 * 9.81 * batting_time])
    return p0, least_squares(miss, guess, xtol=1e-12).x


def true_state(object_name: str, t: float, omega: float = 0.0, theta0: float = 0.0,
               **throw_kw) -> ObjectState:
    """The thrown object's true state at time t (a perfect estimate)."""
    obj = load_object(object_name)
    p0, v0 = throw(object_name, omega=omega, **throw_kw)
    p, v = simulate_reference(p0, v0, omega, obj.e_d, obj.e_m, np.array([t]))
    return ObjectState(t=t, position=p[-1], velocity=v[-1], theta=theta0 + omega * t,
                       omega=omega)


def planner(arm, object_name="pingpong", target="board", target_x=2.5, **settings) -> Planner:
    s = PlannerSettings(**{**FAST, **settings})
    return Planner(PlannerConfig.load(object_name, target, target_x, settings=s, arm=arm))


def at_rest(t: float) -> ArmState:
    return ArmState(t=t, angle=READY.copy())
