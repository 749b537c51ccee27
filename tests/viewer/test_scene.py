"""The viewer's typed input, its adapters and the follow-through, without a browser."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tests.viewer.helpers import PHI, T_A, T_STAR, synthetic_plan, synthetic_scene
from wambat.errors import InputError
from wambat.viewer.adapters import NoSwing, place_target
from wambat.viewer.follow_through import stop_motion
from wambat.viewer.frames import OrthoView, plane_frame, pose_matrix
from wambat.viewer.scene import KNOT, FlightPath


@pytest.fixture(scope="module")
def scene(arm):
    return synthetic_scene(arm)


def test_scene_samples_the_knots_from_t_a_through_t_star_to_rest(arm, scene):
    assert scene.t_a == pytest.approx(T_A, abs=1e-12)
    np.testing.assert_allclose(np.diff(scene.t), KNOT, atol=1e-12)
    assert scene.t_a < scene.t_star == T_STAR < scene.t_end
    plan, _ = synthetic_plan(arm)
    before = scene.t <= T_STAR
    np.testing.assert_allclose(scene.phi[before], plan.trajectory.sample(scene.t[before])[0],
                               atol=1e-12)
    # the follow-through continues the swing: finite differences of φ stay within Ω and
    # the last samples are at rest
    w = np.diff(scene.phi, axis=0) / KNOT
    for k in range(2):
        lo, hi = arm.limits[k].velocity
        assert lo - 1e-9 <= w[:, k].min() and w[:, k].max() <= hi + 1e-9
    np.testing.assert_allclose(w[-5:], 0.0, atol=1e-12)
    k_star = scene.index_at(T_STAR)
    assert np.linalg.norm(scene.phi[k_star] - PHI) < 3.5 * KNOT  # |ω| ≤ 3 rad/s, ≤ 1 ms away


def test_object_follows_the_incoming_then_the_outgoing_flight(scene):
    k = scene.index_at(T_STAR) - 1                         # the last knot before t*
    expect = [np.interp(scene.t[k], scene.incoming.t, scene.incoming.position[:, j])
              for j in range(2)]
    np.testing.assert_allclose(scene.object_position[k], expect, atol=1e-12)
    np.testing.assert_allclose(scene.outgoing.position[0], scene.incoming.position[-1],
                               atol=1e-12)               # the strike happens in place
    after = scene.t > T_STAR
    v_after = np.diff(scene.object_position[after], axis=0)[0] / KNOT
    np.testing.assert_allclose(v_after, [4.7, 3.9], atol=0.05)   # leaves at v_o⁺
    assert scene.outgoing.position[-1, 0] > scene.target.x      # drawn past the board


@pytest.mark.parametrize("v, a", [(-3.0, 0.0), (1.6, -7.5), (-0.56, 4.0), (0.0, 0.0),
                                  (2.0, "bound")])    # ψ* on Ψ's upper bound, by round-off
def test_stop_is_continuous_within_the_acceleration_range_and_ends_at_rest(arm, v, a):
    limits = arm.limits[1]
    a = limits.acceleration[1] * (1 + 1e-15) + 1e-12 if a == "bound" else a
    stop = stop_motion(2.0, v, a, limits)
    s = np.linspace(0.0, stop.duration, 20001)                    # dense sampling
    q, w, acc = stop.sample(s)
    assert (q[0], w[0], acc[0]) == pytest.approx((2.0, v, a), abs=1e-12)
    assert w[-1] == pytest.approx(0.0, abs=1e-12)
    lo, hi = limits.acceleration
    assert lo - 1e-9 <= acc.min() and acc.max() <= hi + 1e-9
    assert stop.duration <= 2.0
    # the closed-form angle is the integral of the velocity (trapezoid as the referee)
    integral = 2.0 + np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(s))])
    np.testing.assert_allclose(q, integral, atol=1e-8)
    # the law's acceleration has corners (its jerk steps): there the difference is <= J Δs
    np.testing.assert_allclose(np.gradient(w, s)[100:-100], acc[100:-100],
                               atol=max(1e-3, limits.jerk[1] * (s[1] - s[0])))


def test_stop_outside_the_acceleration_range_is_refused(arm):
    with pytest.raises(InputError, match="acceleration = 50.0"):
        stop_motion(0.0, 1.0, 50.0, arm.limits[0])


def test_scene_rejects_off_knot_times_and_bad_normals(scene):
    t = scene.t.copy()
    t[3] += 1e-4
    with pytest.raises(InputError, match="spaced by the knot 0.002"):
        dataclasses.replace(scene, t=t)
    with pytest.raises(InputError, match="contact_normal .* must have unit length"):
        dataclasses.replace(scene, contact_normal=np.array([1.0, 1.0]))
    with pytest.raises(InputError, match="t_star = 2.0 must lie in"):
        dataclasses.replace(scene, t_star=2.0)
    with pytest.raises(InputError, match="side = 0"):
        dataclasses.replace(scene, side=0)
    with pytest.raises(InputError, match="all be None .*got None for contact_point, outgoing"):
        dataclasses.replace(scene, contact_point=None, outgoing=None)
    with pytest.raises(InputError, match="position of shape"):
        FlightPath(np.arange(3.0), np.zeros((4, 2)))


def test_target_placement_checks_the_range():
    assert place_target("board").x == pytest.approx(0.5 * (1.9377 + 3.1577))
    with pytest.raises(InputError, match="target x = 5.0 must lie in the board"):
        place_target("board", 5.0)
    with pytest.raises(InputError, match="target = 'hoop' must be one of"):
        place_target("hoop")


def test_drawn_bat_lies_where_the_planar_model_puts_it(arm):
    """The viewer poses the URDF's primitives by Pinocchio; the board's centre, taken back
    into Π, is the planar model's bat middle (mount + l_b/2 along the bat, eq. (41)-(42))."""
    from wambat.viewer.draw import _CYLINDER_TO_Z, arm_placements

    frame = plane_frame(arm)
    visual = arm.geometry_models()[0]
    fixes = {o.name: np.eye(4) for o in visual.geometryObjects}
    for phi in np.random.default_rng(42).uniform([-0.4, -0.2], [1.5, 3.0], (20, 2)):
        board = arm_placements(arm, visual, fixes, phi)["bat_board_0"][:3, 3]
        in_plane = frame.rotation().T @ (board - frame.origin)
        middle = arm.link2_end(phi) - 0.5 * arm.l_b * arm.tangent(phi, 1)
        np.testing.assert_allclose(in_plane, [*middle, 0.0], atol=1e-9)
    assert np.allclose(_CYLINDER_TO_Z[:3, :3] @ [0, 1, 0], [0, 0, 1])  # meshcat y -> URDF z


def test_pose_matrix_and_camera_pixels():
    from wambat.model.arm import load_arm

    frame = plane_frame(load_arm())
    T = pose_matrix(frame, np.array([1.0, 2.0]), np.pi / 2)
    np.testing.assert_allclose(T[:3, 3], frame.to_world(np.array([1.0, 2.0])), atol=1e-12)
    np.testing.assert_allclose(T[:3, 0], frame.y_axis, atol=1e-12)   # body x turned onto Π's y
    cam = OrthoView(centre=(1.0, 0.5), height=2.0, width_px=1000, height_px=500)
    np.testing.assert_allclose(cam.pixel(np.array([1.0, 0.5])), [500, 250])
    np.testing.assert_allclose(cam.pixel(np.array([2.0, 1.5])), [750, 0])


def _meets_its_contact(arm, scene) -> None:
    """At the knot nearest t* the bat's face passes the planned contact point (within the bat's
    travel in 1 ms) and the object's centre is one radius from it along the normal."""
    assert not isinstance(scene, NoSwing), scene
    k = scene.index_at(scene.t_star)
    a = arm.contact_offset(scene.phi[k], scene.contact_point, scene.side)
    face = arm.contact_point(scene.phi[k], a, scene.side, offset=arm.face_offset)
    assert np.linalg.norm(face - scene.contact_point) < 3.5e-3 * 1.0     # |u_b| < 3.5 m/s
    centre = np.array([np.interp(scene.t_star, scene.incoming.t, scene.incoming.position[:, j])
                       for j in range(2)])
    gap = float((centre - scene.contact_point) @ scene.contact_normal)
    assert gap == pytest.approx(0.02, abs=1e-3)                          # the ball's radius


def test_planner_cycle_on_the_demo_throw_gives_a_scene_that_meets_its_contact(arm):
    """`wambat preview`'s scene without --state: one planning cycle on the demo's throw."""
    from wambat.viewer.planned_scene import scene_from_planner

    scene = scene_from_planner()
    _meets_its_contact(arm, scene)
    assert 0.0 < scene.t_a - 0.19 < 0.02 and scene.incoming.sigma is not None


def test_planner_cycle_from_a_given_state_gives_a_scene_that_meets_its_contact(arm):
    """`wambat preview --state`: the demo's throw's true state at 0.2 s, given."""
    from wambat.planning import ObjectState, PlannerConfig
    from wambat.viewer.planned_scene import scene_from_state

    placed = place_target("board", 2.5)
    config = PlannerConfig.load("pingpong", "board", placed.x, arm=arm)
    state = ObjectState(t=0.2, position=np.array([2.7893, 0.9253]),
                        velocity=np.array([-5.2069, 1.7351]))
    scene = scene_from_state(config, state, placed)
    _meets_its_contact(arm, scene)
    assert scene.t_a == pytest.approx(0.2 + config.tau_p) and scene.incoming.sigma is None
