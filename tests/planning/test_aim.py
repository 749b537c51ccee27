"""Aim points inside the target (`planning.aim`) and the planner that falls back to them."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from tests.planning.helpers import at_rest, planner, true_state
from tests.planning.test_planner import recheck
from wambat.config import load_experiments
from wambat.errors import InputError
from wambat.planning import NoPlan, Plan, Planner, Replanner
from wambat.planning.aim import AimingPlanner, aim_points
from wambat.planning.types import Reason

T0 = 0.20    # [s] the planning frame of the demo's throw (tests/planning/test_planner.py)


def test_aim_points_move_along_the_axis_each_judge_reads_nearest_first():
    targets = load_experiments().targets
    d = np.array([2.5, 0.3])
    expected = {"board": (1, 0.12), "pins": (1, 0.1175), "net": (0, 0.11), "rings": (0, 0.1)}
    for name, (axis, half) in expected.items():
        points = aim_points(targets[name], d, 0.5)
        step = np.zeros(2)
        step[axis] = 0.5 * half
        assert len(points) == 2, name
        assert np.allclose(points[0], d + step, atol=1e-12), name
        assert np.allclose(points[1], d - step, atol=1e-12), name
        assert np.allclose(points[0] + points[1], 2 * d), name     # symmetric about d
    assert aim_points(targets["net"], d, 0.0) == ()


def test_bad_aim_fractions_and_centres_are_named():
    net = load_experiments().targets["net"]
    for bad in (-0.1, 1.5, float("nan")):
        with pytest.raises(InputError, match="aim fraction"):
            aim_points(net, (2.5, 0.3), bad)
    with pytest.raises(InputError, match="aim centre"):
        aim_points(net, (2.5, float("inf")), 0.5)
    with pytest.raises(InputError, match="kind"):
        aim_points(replace(net, kind="hoop"), (2.5, 0.3), 0.5)


class _Stub:
    """A planner stand-in returning a fixed result and counting its calls."""

    def __init__(self, result):
        self.result, self.calls = result, 0
        self.config = "stub"

    def plan(self, estimate, arm_state, t0):
        self.calls += 1
        return self.result


def test_fallbacks_are_tried_only_after_the_centres_no_task_and_in_order():
    for reason in Reason:
        first, second = _Stub(NoPlan(0.0, Reason.NO_TASK)), _Stub(NoPlan(0.0, Reason.NO_POSE))
        centre = _Stub(NoPlan(0.0, reason))
        aiming = AimingPlanner(centre, [first, second])  # type: ignore[arg-type, list-item]
        result = aiming.plan(None, None, 0.0)             # type: ignore[arg-type]
        tried = reason is Reason.NO_TASK
        assert (first.calls, second.calls) == ((1, 1) if tried else (0, 0)), reason
        assert result is centre.result                    # no fallback planned: the centre's
    plan = object.__new__(Plan)                           # a Plan's type is all that is read
    centre, hit, never = _Stub(NoPlan(0.0, Reason.NO_TASK)), _Stub(plan), _Stub(plan)
    aiming = AimingPlanner(centre, [hit, never])          # type: ignore[arg-type, list-item]
    assert aiming.plan(None, None, 0.0) is plan           # type: ignore[arg-type]
    assert (hit.calls, never.calls, aiming.fallback_plans) == (1, 0, 1)
    assert aiming.config == "stub"
    aiming.plan(None, None, 0.0)                          # type: ignore[arg-type]
    assert centre.calls == 2                              # every cycle starts at the centre


def test_a_fallback_plan_meets_its_own_aim_point_inside_the_target(arm):
    """The demo's ball throw with d moved 0.5 m up (no state sends the ball there: NO_TASK),
    inside a board 2 m high: the nearer fallback d + 0.5 m is out of reach too, the farther
    one (the board's usual height) plans, and its plan passes every constraint again with its
    own aim point, the crossing within 1 mm of it and inside the board."""
    state = true_state("pingpong", T0)
    base = planner(arm)
    d = base.config.target + [0.0, 0.5]
    board = replace(load_experiments().targets["board"], y=float(d[1]),
                    size={"height": 2.0})
    fallbacks = [Planner(replace(base.config, target=p)) for p in aim_points(board, d, 0.5)]
    centre = Planner(replace(base.config, target=d))
    aiming = AimingPlanner(centre, fallbacks)
    assert centre.plan(state, at_rest(T0), T0).reason is Reason.NO_TASK
    assert fallbacks[0].plan(state, at_rest(T0), T0).reason is Reason.NO_TASK
    plan = aiming.plan(state, at_rest(T0), T0)
    assert isinstance(plan, Plan) and aiming.fallback_plans == 1
    assert np.allclose(plan.target, fallbacks[1].config.target)
    assert np.allclose(plan.target, base.config.target)
    recheck(plan, fallbacks[1], at_rest(T0))    # (53) again: within 1 mm of its own point
    assert abs(plan.predicted_crossing[1] - plan.target[1]) < 1e-3
    assert abs(plan.predicted_crossing[1] - board.y) <= 0.5 * board.size["height"]


def test_no_fallbacks_is_the_old_loop_and_a_centre_plan_never_asks_them(arm):
    """Replanner without fallbacks and with fallbacks that must never be asked (the centre
    plans every cycle) adopt the same plans, bit for bit."""
    period = 1 / 142
    never = _Stub(None)
    old = Replanner(planner(arm), (0.0, 1.6))
    new = Replanner(planner(arm), (0.0, 1.6), fallbacks=[never])  # type: ignore[list-item]
    for k in range(3):
        t0 = T0 + k * period
        a, b = old.cycle(true_state("pingpong", t0), t0), new.cycle(
            true_state("pingpong", t0), t0)
        assert isinstance(a, Plan) and isinstance(b, Plan)
        for name in ("t_star", "phi", "omega", "velocity_after", "predicted_crossing"):
            assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert never.calls == 0
    assert old.aiming is None

