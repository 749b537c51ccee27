"""The honest start (`wambat.sim.ready_start`): the predicted path, the rest-to-rest time, the
ready motion as a reference, and a closed loop in which nothing reads the true path."""

from __future__ import annotations

import functools
import json

import numpy as np
import pytest

from wambat.config import load_object
from wambat.errors import InputError
from wambat.planning.types import ObjectState
from wambat.prediction import get_predictor
from wambat.sim.closed_loop import EpisodeSettings, default_planner, run_episode
from wambat.sim.flight import BodyState, fly
from wambat.sim.ready_start import (
    NEUTRAL_POSE,
    PredictedPath,
    ReadyStart,
    rest_to_rest_time,
)
from wambat.sim.shapes import object_shape
from wambat.sim.throws import throw_generators

BEST = {"predictor": "rk4", "generator": "quartic", "inertia": "arm", "mode": "region"}


def test_predicted_path_is_the_flight_model_from_the_estimate():
    """With the true world equal to the planner's belief (Table 2's e_d, e_m, no spin decay),
    the path predicted from the true state is the true flight within 10 µm and 1e-5 rad."""
    obj = load_object("dumbbell")
    start = BodyState(0.2, np.array([3.0, 0.2]), np.array([-6.0, 3.0]), 0.4, 9.0)
    true = fly(start, 1.0, obj.e_d, obj.e_m)          # no spin decay
    state = ObjectState(t=0.2, position=start.position, velocity=start.velocity, theta=0.4,
                        omega=9.0)
    path = PredictedPath(state, get_predictor("rk4"), obj.e_d, obj.e_m, horizon=1.0)
    t = np.linspace(0.2, 1.2, 101)
    got, ref = path.states(t), true.states(t)
    assert np.max(np.abs(got[:, :2] - ref[:, :2])) < 1e-5
    assert np.max(np.abs(got[:, 4] - ref[:, 4])) < 1e-5
    assert np.allclose(path.states(np.array([0.0]))[0, :2], start.position)   # before t0
    x = path.crossing_time(0.3)
    k = np.flatnonzero(ref[:, 0] <= 0.3)[0]
    assert t[k - 1] <= x <= t[k] + 1e-3


@pytest.mark.parametrize("distance", [0.05, 0.2, 0.32, 0.7, 2.0])
def test_rest_to_rest_time_against_integrating_the_speed_profile(distance):
    """max(√(2ax), v, √(2a(Δ−x)))-limited speed integrated over the distance, t = ∫ dx / ẋ."""
    v, a = np.array([1.6, 5.0]), np.array([8.0, 60.0])
    x = np.linspace(0.0, distance, 400001)[1:-1]
    speed = np.minimum(v[0], np.sqrt(2 * a[0] * np.minimum(x, distance - x)))
    numeric = np.trapezoid(1.0 / speed, x) + 2 * np.sqrt(2 * x[0] / a[0])   # the two ends
    got = rest_to_rest_time(np.zeros(2), np.array([distance, 0.0]), v, a)
    assert got == pytest.approx(numeric, rel=2e-3)
    # the slower joint decides
    assert rest_to_rest_time(np.zeros(2), np.array([0.01, 3.0]), v, a) == pytest.approx(
        3.0 / 5.0 + 5.0 / 60.0)


def test_ready_motion_reference_is_rest_then_the_motion_then_rest(arm):
    obj = load_object("pingpong")
    start = ReadyStart(arm, obj, object_shape(obj), None, 0.30)
    a, b = np.array(NEUTRAL_POSE), np.array([-0.15, 2.0])
    ready = start.motion(0.5, a, b)
    assert ready is not None and ready.t_end > 0.5
    before = ready.at(0.3)
    assert np.allclose(before.angle, a) and np.allclose(before.velocity, 0.0)
    after = ready.at(ready.t_end + 0.01)
    assert np.allclose(after.angle, b, atol=1e-6)
    assert np.allclose(after.velocity, 0.0) and np.allclose(after.acceleration, 0.0)
    t = np.arange(0.5, ready.t_end, 1e-3)
    w = np.array([ready.at(x).velocity for x in t])
    q = np.array([ready.at(x).angle for x in t])
    assert np.all(np.abs(w) <= np.array([1.6, 5.0]) + 1e-9)
    # the velocity is the angle's derivative (central differences, 1 ms)
    assert np.max(np.abs((q[2:] - q[:-2]) / 2e-3 - w[1:-1])) < 0.05
    assert start.motion(0.5, a, a) is None     # nothing to move
    # toppra's 5 % margin is overshot between its grid points on this one (J2 by 1 %): a
    # wider margin is tried, and the motion is within the limits on the dense check
    wide = start.motion(0.0, a, np.array([-0.15, 1.2]))
    assert wide is not None
    t = np.arange(0.0, wide.t_end, 1e-4)
    acc = np.array([wide.at(x).acceleration for x in t])
    assert np.all(np.abs(acc) <= np.array([8.0, 60.0]) + 1e-9)


def test_ready_start_needs_the_arm_in_process(arm):
    settings = EpisodeSettings("pingpong", "board", rest="ready", record_series=False)
    with pytest.raises(InputError, match="rest = 'ready' needs the arm in process"):
        run_episode(settings, 14, 0, throw_generators(14, 1)[0], arm,
                    functools.partial(default_planner, **BEST),
                    arm_link=lambda *a: None)


def test_the_ready_start_reads_no_true_path(arm, monkeypatch):
    """Seed 14, ball throw 1, the real planner: with `rest="ready"` the true-path rules of
    `sim.rest` (as closed_loop calls them) are never called; the arm rests at the neutral pose
    until the ready motion, whose reference joins the first swing without a jump (angle
    continuous; the velocity's step per tick within the acceleration limits)."""
    import wambat.sim.closed_loop as loop

    def forbidden(*args, **kwargs):
        raise AssertionError("the true path was read")

    for name in ("batting_poses", "ready_pose", "planner_probe"):
        monkeypatch.setattr(loop, name, forbidden)
    settings = EpisodeSettings("pingpong", "board", rest="ready")
    ep = run_episode(settings, 14, 1, throw_generators(14, 2)[1], arm,
                     functools.partial(default_planner, **BEST))
    assert ep.rest["rule"] == "ready" and ep.rest["pose"] == list(NEUTRAL_POSE)
    ready = ep.rest["ready"]
    assert ready is not None and ready["start"] >= ready["decided_at"]
    assert ep.plans > 0
    last = ep.last_plan          # recorded for the audit of the strike against the plan
    assert last is not None and last["t0"] < last["t_star"]
    assert json.loads(json.dumps(ep.record()))["last_plan"]["t_star"] == last["t_star"]
    s = ep.series
    assert np.allclose(s.ref_angle[s.tick_t < ready["decided_at"]], NEUTRAL_POSE)
    before_strike = s.tick_t < (ep.strike.time if ep.strike is not None else np.inf)
    q, w = s.ref_angle[before_strike], s.ref_velocity[before_strike]
    dt = 2e-3
    steps = np.max(np.abs(np.diff(w, axis=0)), axis=0)
    assert np.all(steps <= np.array([8.0, 60.0]) * dt * 1.05), steps
    assert np.all(np.max(np.abs(np.diff(q, axis=0)), axis=0) <= np.array([1.6, 5.0]) * dt * 1.05)


def test_the_neutral_start_reads_no_true_path(arm, monkeypatch):
    """`rest="neutral"` (the default): the arm rests at the neutral pose, no ready motion, and
    the true-path rules are never called (a test-double planner, so that it is quick)."""
    import wambat.sim.closed_loop as loop
    from tests.sim.test_closed_loop import StillBatPlanner

    def forbidden(*args, **kwargs):
        raise AssertionError("the true path was read")

    for name in ("batting_poses", "ready_pose", "planner_probe"):
        monkeypatch.setattr(loop, name, forbidden)
    assert EpisodeSettings().rest == "neutral"
    ep = run_episode(EpisodeSettings("pingpong", "board"), 14, 0, throw_generators(14, 1)[0],
                     arm, StillBatPlanner)
    assert ep.rest == {"rule": "neutral", "pose": list(NEUTRAL_POSE), "ready": None}
    assert np.allclose(ep.series.arm_angle[0], NEUTRAL_POSE)
