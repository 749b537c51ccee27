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


TAU_P = 0.02   # [s] switch delay of the scenario spaces (any positive value serves)
# object, target, target x [m], batting point [m], spin [rad/s]
SCENARIOS = [("pingpong", "board", 2.5, (0.30, 0.40), 0.0),
             ("dumbbell", "pins", 2.6, (0.40, 0.60), 0.0),
             ("square", "net", 2.7, (0.40, 0.60), -2.0)]


def scenario_spaces(arm, scenario, dts=(0.0,), t0: float = 0.2, **settings) -> list:
    """The state spaces of one of `SCENARIOS` planned from rest at t0 [s], at the initial t*
    shifted by each of `dts` [s] (those with a space; a NoPlan is left out)."""
    name, target, x, point, omega = scenario
    pl = planner(arm, name, target, x, **settings)
    state = true_state(name, t0, omega=omega, batting_point=point)
    start = pl._start(at_rest(t0), t0 + TAU_P)
    t_star = pl.initial_t_star(state, at_rest(t0), t0 + TAU_P)
    spaces = (pl.space_at(pl.predict(state, t_star + dt), start, t0 + TAU_P) for dt in dts)
    return [space for space in spaces if not hasattr(space, "reason")]
