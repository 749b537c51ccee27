"""The rest pose before a throw (`wambat.sim.rest`): clear of the path, near the batting poses."""

from __future__ import annotations

import numpy as np
import pytest

from wambat.config import load_experiments, load_object
from wambat.errors import InputError
from wambat.sim.contact import bat_shape
from wambat.sim.noise import NoiseModel
from wambat.sim.rest import (
    READY_CLEARANCE,
    REST_CANDIDATES,
    batting_poses,
    ready_pose,
    travel_time,
)
from wambat.sim.shapes import distance, object_shape, place
from wambat.sim.throws import LaunchRanges, draw_throw, throw_generators

OLD_POSES = ((0.0, 1.6), (0.4, 1.6), (-0.3, 1.6))   # the fixed order used before


def _throw(k: int, seed: int = 14, name: str = "pingpong"):
    """Throw k of the campaign `seed` as run_episode draws it (world, target, throw)."""
    obj = load_object(name)
    rng = throw_generators(seed, k + 1)[k]
    world_rng, throw_rng, _ = (np.random.default_rng(s) for s in
                               np.random.SeedSequence(rng.integers(2**63)).spawn(3))
    world = NoiseModel().draw(world_rng, obj.e_d, obj.e_m, obj.restitution, obj.friction)
    target = load_experiments().targets["board"]
    target_x = float(throw_rng.uniform(*target.x_range))
    throw = draw_throw(throw_rng, k, world.e_d, world.e_m, world.spin_decay_time,
                       LaunchRanges.for_object(obj.name))
    return obj, np.array([target_x, target.y]), throw


def _gap(arm, pose, shape, states) -> float:
    """Smallest gap [m] between the bat at pose and the object at the states (T, 6)."""
    bat = bat_shape(arm, np.asarray(pose, dtype=float))
    return min(distance(bat, place(shape, s[:2], s[4])).gap for s in states)


def test_travel_time_is_the_slowest_joint_to_the_nearest_pose():
    targets = np.array([[0.8, 1.0], [0.1, 2.0]])
    # to (0.8, 1.0): max(0.8/1.6, 1.0/5) = 0.5; to (0.1, 2.0): max(0.1/1.6, 0.4/5) = 0.08
    assert travel_time(np.array([0.0, 1.6]), targets, np.array([1.6, 5.0])) == pytest.approx(0.08)
    assert travel_time(np.array([0.0, 1.6]), np.zeros((0, 2)), np.array([1.6, 5.0])) == np.inf


def test_rest_pose_is_clear_and_nearest_the_batting_poses(arm):
    for k in (0, 4, 6):
        obj, _, throw = _throw(k)
        shape = object_shape(obj)
        batting = batting_poses(arm, obj, throw.flight, 0.30)
        assert len(batting) > 0
        t_end = min(throw.zone_time + 0.4, throw.flight.t_end)
        rest = ready_pose(arm, REST_CANDIDATES, throw.flight, shape, t_end, batting)
        states = throw.flight.states(np.arange(0.0, t_end, 0.005))  # finer than the rule's
        assert _gap(arm, rest, shape, states) >= READY_CLEARANCE - 5e-3   # the rule: 10 ms
        vmax = np.array([1.6, 5.0])
        best = travel_time(rest, batting, vmax)
        for pose in REST_CANDIDATES:
            if travel_time(np.asarray(pose), batting, vmax) < best - 1e-12:
                # a nearer candidate is not clear
                assert _gap(arm, pose, shape, states) < READY_CLEARANCE + 5e-3, pose


def test_rest_pose_leaves_joint1_a_reachable_velocity(arm):
    """Seed 14, ball throw 4: from the old order's (0.4, 1.6) no feasible pose has a reachable
    ω1 at the planner's t*; from the new rest pose some have (true state at t0 = 0.2 s)."""
    from wambat.planning.types import ArmState, ObjectState
    from wambat.sim.closed_loop import default_planner

    obj, d, throw = _throw(4)
    shape = object_shape(obj)
    t_end = min(throw.zone_time + 0.4, throw.flight.t_end)
    old = ready_pose(arm, OLD_POSES, throw.flight, shape, t_end)
    new = ready_pose(arm, REST_CANDIDATES, throw.flight, shape, t_end,
                     batting_poses(arm, obj, throw.flight, 0.30))
    assert not np.allclose(old, new)
    planner = default_planner(arm, obj, d)
    t0 = 0.2
    s = throw.flight.state(t0)
    state = ObjectState(t=t0, position=s.position, velocity=s.velocity, theta=s.angle,
                        omega=s.spin)
    reachable = {}
    for name, pose in (("old", old), ("new", new)):
        arm_state = ArmState(t=t0, angle=pose.copy(), velocity=np.zeros(2),
                             acceleration=np.zeros(2), running=None)
        t_a = t0 + planner.config.tau_p
        t_star = planner.initial_t_star(state, arm_state, t_a)
        space = planner.space_at(planner.predict(state, t_star), planner._start(arm_state, t_a),
                                 t_a)
        lo, _ = space.reach1.bounds()
        reachable[name] = int(np.sum(np.isfinite(lo)))
    assert reachable["old"] == 0
    assert reachable["new"] > 0


def test_rest_pose_needs_a_candidate(arm):
    obj, _, throw = _throw(0)
    with pytest.raises(InputError, match="ready_poses"):
        ready_pose(arm, (), throw.flight, object_shape(obj), 0.5)


def test_rest_pose_outside_the_joint_ranges_is_refused(arm):
    obj, _, throw = _throw(0)
    with pytest.raises(InputError, match=r"-0\.4"):
        ready_pose(arm, ((-0.4, 1.6),), throw.flight, object_shape(obj), 0.5)


def test_probe_picks_the_first_clear_pose_it_accepts(arm):
    obj, _, throw = _throw(4)
    shape = object_shape(obj)
    t_end = min(throw.zone_time + 0.4, throw.flight.t_end)
    batting = batting_poses(arm, obj, throw.flight, 0.30)
    asked = []

    def probe(pose):
        asked.append(tuple(pose))
        return pose[1] >= 2.0

    rest = ready_pose(arm, REST_CANDIDATES, throw.flight, shape, t_end, batting, probe)
    assert rest[1] >= 2.0 and tuple(rest) == asked[-1]
    assert all(p[1] < 2.0 for p in asked[:-1])
    states = throw.flight.states(np.arange(0.0, t_end, 0.005))
    assert _gap(arm, rest, shape, states) >= READY_CLEARANCE - 5e-3
    never = ready_pose(arm, REST_CANDIDATES, throw.flight, shape, t_end, batting,
                       lambda pose: False)
    assert np.allclose(never, ready_pose(arm, REST_CANDIDATES, throw.flight, shape, t_end,
                                         batting))   # none accepted: the nearest clear one


def test_planner_probe_finds_a_rest_pose_that_plans(arm):
    """Seed 14, ball throw 4: the nearest clear poses leave no plan (ω2 < 0 is wanted);
    the probed rest pose gives the real planner a plan from the true state."""
    from wambat.sim.closed_loop import default_planner
    from wambat.sim.rest import planner_probe

    obj, d, throw = _throw(4)
    shape = object_shape(obj)
    t_end = min(throw.zone_time + 0.4, throw.flight.t_end)
    batting = batting_poses(arm, obj, throw.flight, 0.30)
    probe = planner_probe(default_planner(arm, obj, d), throw.flight)
    nearest = ready_pose(arm, REST_CANDIDATES, throw.flight, shape, t_end, batting)
    rest = ready_pose(arm, REST_CANDIDATES, throw.flight, shape, t_end, batting, probe)
    assert not probe(nearest)
    assert probe(rest)


def test_probe_falls_back_to_poses_in_the_path(arm):
    """When the planner plans from no clear candidate, the ones whose resting bat lies in
    the path are probed (the swing moves the bat away), nearest the batting poses first."""
    obj, _, throw = _throw(4)
    shape = object_shape(obj)
    t_end = min(throw.zone_time + 0.4, throw.flight.t_end)
    batting = batting_poses(arm, obj, throw.flight, 0.30)
    states = throw.flight.states(np.arange(0.0, t_end, 0.01))   # the rule's own sampling
    in_path = {p for p in REST_CANDIDATES if _gap(arm, p, shape, states) < READY_CLEARANCE}
    assert in_path
    rest = ready_pose(arm, REST_CANDIDATES, throw.flight, shape, t_end, batting,
                      lambda pose: tuple(pose) in in_path)
    assert tuple(rest) in in_path
    vmax = np.array([1.6, 5.0])
    assert travel_time(rest, batting, vmax) == pytest.approx(
        min(travel_time(np.asarray(p), batting, vmax) for p in in_path))
