"""Every returned state re-checked independently against the sixteen constraints of Fig. 10
and the stop constraint (`wambat.planning.stopping`).

The impact is solved again by the scalar `impact.solve` with W of (57) and eqs. (6), (7)
written out here; the post-impact flight is predicted again (the planner's predictor on a fine
grid, and the reference integrator DOP853 of eq. (35)); the trajectories are sampled by the
dense validator; the pose by forward kinematics.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

from tests.planning.helpers import at_rest, planner, true_state
from tests.planning.test_stopping import recheck_stop
from wambat.model.flight import simulate_reference
from wambat.model.impact import inverse_inertia_object, solve
from wambat.planning import ArmState, Plan
from wambat.prediction import task_test
from wambat.trajectory.dense_check import dense_check

T0 = 0.20   # [s] the planning frame of the demo's throw


def _reference_crossing(p, v, w, obj, d_x):
    """y at x = d_x of the flight from (p, v, ω) integrated by the reference (DOP853)."""
    def x_minus(t):
        return simulate_reference(p, v, w, obj.e_d, obj.e_m, np.array([t]))[0][0, 0] - d_x

    t = brentq(x_minus, 1e-6, 2.0, xtol=1e-12)
    return simulate_reference(p, v, w, obj.e_d, obj.e_m, np.array([t]))[0][0]


def recheck(plan: Plan, pl, arm_state: ArmState, limit_tol: float = 1e-9) -> None:
    """Assert every constraint of Fig. 10 and the plan's own figures, recomputed.

    limit_tol: relative slack of the dense check (of each range's width)."""
    arm, obj, s = pl.config.arm, pl.config.obj, pl.config.settings
    phi, omega, side = plan.phi, plan.omega, plan.side
    # (44), (48), (49): the bat's face on c with normal n̂, c on the bat, angles in range
    c = arm.contact_point(phi, plan.contact_offset, side, offset=arm.face_offset)
    assert np.allclose(c, plan.contact_point, atol=1e-9)
    assert np.allclose(arm.normal(phi, side), plan.normal, atol=1e-9)
    assert 0 < -side * plan.contact_offset <= arm.l_b + 1e-12
    for k in range(2):
        lo, hi = pl.ranges[k]
        assert lo <= phi[k] <= hi
        assert arm.limits[k].velocity[0] <= omega[k] <= arm.limits[k].velocity[1]   # (58)
    # c lies on the object's boundary at its predicted pose: ‖c − o_o‖ for the ball
    o = plan.object_at_t_star
    r_o = plan.contact_point - o.position
    if obj.shape == "ball":
        assert np.linalg.norm(r_o) == pytest.approx(obj.geometry["diameter"] / 2, abs=1e-9)
    # (55) and the impact solved again, eqs. (2), (6), (7), (52), (57)
    u_b = arm.contact_velocity(phi, omega, plan.contact_offset, side, offset=arm.face_offset)
    u_o = o.velocity + o.omega * np.array([-r_o[1], r_o[0]])
    v_minus = u_o - u_b
    assert v_minus @ plan.normal < 0                                                # (55)
    W = inverse_inertia_object(obj.mass, obj.moment_of_inertia, r_o)
    hit = solve(W, plan.normal, v_minus, obj.friction, obj.restitution)
    v_plus = o.velocity + hit.impulse / obj.mass                                    # eq. (6)
    w_plus = o.omega + (r_o[0] * hit.impulse[1] - r_o[1] * hit.impulse[0]) / obj.moment_of_inertia
    assert np.allclose(v_plus, plan.velocity_after, atol=1e-9)
    assert w_plus == pytest.approx(plan.spin_after, abs=1e-6)
    # (53): the flight predicted again crosses d within 1 mm under the planner's predictor
    cross = task_test(o.position, v_plus, w_plus, obj.e_d, obj.e_m, plan.target, 2.0,
                      predictor=s.predictor, n_grid=400)
    assert bool(cross.found) and abs(float(cross.dy)) < 1e-3
    assert np.allclose(cross.p, plan.predicted_crossing, atol=1e-6)
    # (59)-(64): both trajectories, sampled densely, stay within every range and reach ξ
    traj = plan.trajectory
    assert traj.t_start == pytest.approx(plan.t0 + pl.config.tau_p)
    q_a, qd_a, qdd_a = arm_state.at(traj.t_start)
    q0, qd0, qdd0 = traj.sample(np.array(traj.t_start))
    assert np.allclose(q0, q_a) and np.allclose(qd0, qd_a) and np.allclose(qdd0, qdd_a)
    q1, qd1, _ = traj.sample(np.array(plan.t_star))
    assert np.allclose(q1, phi, atol=1e-9) and np.allclose(qd1, omega, atol=1e-9)
    for k in range(2):
        report = dense_check(traj.joints[k], pl.limits[k])
        for name in ("angle", "velocity", "acceleration"):
            width = np.ptp(getattr(pl.limits[k], name))
            assert float(np.max(report.limits[name].violation)) <= limit_tol * width, (k, name)
    recheck_stop(plan, arm)          # the seventeenth: the arm can stop after ξ


@pytest.fixture(scope="module")
def ball_plans(arm):
    state = true_state("pingpong", T0)
    out = {}
    for mode in ("paper", "region"):
        pl = planner(arm, mode=mode)
        out[mode] = (pl, pl.plan(state, at_rest(T0), T0))
    return out


@pytest.mark.parametrize("mode", ["paper", "region"])
def test_ball_plan_satisfies_all_sixteen_constraints(ball_plans, mode):
    pl, plan = ball_plans[mode]
    assert isinstance(plan, Plan), plan
    assert plan.mode == mode and plan.region_area > 0
    recheck(plan, pl, at_rest(T0))


@pytest.mark.parametrize("mode", ["paper", "region"])
def test_perfect_estimate_and_ideal_arm_reach_the_target(ball_plans, mode):
    """The true ball at t* (the throw integrated by the reference, DOP853), struck by the
    planned ξ with the ideal arm (W of (57)), then flown by the reference: it passes d
    within the planner's 1 mm plus the RK4 predictors' own errors on these flights
    (incoming, measured as the predicted vs true state at t*, and outgoing)."""
    from tests.planning.helpers import throw

    pl, plan = ball_plans[mode]
    arm, obj = pl.config.arm, pl.config.obj
    p0, v0 = throw("pingpong")
    p_true, v_true = (x[0] for x in simulate_reference(p0, v0, 0.0, obj.e_d, obj.e_m,
                                                        np.array([plan.t_star])))
    o = plan.object_at_t_star
    incoming_error = float(np.linalg.norm(o.position - p_true))
    assert incoming_error < 1e-4
    r_o = plan.contact_point - p_true
    u_b = arm.contact_velocity(plan.phi, plan.omega, plan.contact_offset, plan.side,
                               offset=arm.face_offset)
    W = inverse_inertia_object(obj.mass, obj.moment_of_inertia, r_o)
    hit = solve(W, plan.normal, v_true - u_b, obj.friction, obj.restitution)
    v_plus = v_true + hit.impulse / obj.mass
    w_plus = (r_o[0] * hit.impulse[1] - r_o[1] * hit.impulse[0]) / obj.moment_of_inertia
    ref = _reference_crossing(p_true, v_plus, w_plus, obj, plan.target[0])
    predicted = task_test(o.position, plan.velocity_after, plan.spin_after, obj.e_d, obj.e_m,
                          plan.target, 2.0, predictor="rk4", n_grid=400)
    ref_planned = _reference_crossing(o.position, plan.velocity_after, plan.spin_after, obj,
                                      plan.target[0])
    outgoing_error = abs(float(predicted.p[1]) - ref_planned[1])
    assert outgoing_error < 1e-3
    # the incoming error (2e-7 m measured) moves the contact and the launch point; its effect
    # at d is allowed 20× itself (the outgoing flight's lever); the miss measured is 3.4e-5 m
    assert abs(ref[1] - plan.target[1]) <= 1e-3 + outgoing_error + 20 * incoming_error


def test_replanning_continues_the_running_trajectories(arm, ball_plans):
    """The next frame's plan switches in at its t_a with the running plan's state there."""
    pl, first = ball_plans["paper"]
    t1 = T0 + 1.0 / 142.0
    running = ArmState(t=t1, angle=first.trajectory.sample(np.array(t1))[0],
                       velocity=first.trajectory.sample(np.array(t1))[1],
                       acceleration=first.trajectory.sample(np.array(t1))[2],
                       running=first.trajectory)
    second = pl.plan(true_state("pingpong", t1), running, t1)
    assert isinstance(second, Plan), second
    assert second.t_star == pytest.approx(first.t_star)        # t* initialised from the plan
    recheck(second, pl, running)


@pytest.mark.parametrize("inertia", ["arm"])
def test_arm_inclusive_inertia_plans_and_crosses_the_target(arm, inertia):
    # 32 values of ω2: at 16 (0.67 rad/s apart) this region's cells all end at ω2 = −3 rad/s
    # with J2 braking too hard to stop within Ω2 (the stop constraint, planning/stopping)
    pl = planner(arm, mode="region", inertia=inertia, omega2_samples=32)
    plan = pl.plan(true_state("pingpong", T0), at_rest(T0), T0)
    assert isinstance(plan, Plan), plan
    assert abs(plan.miss) < 1e-3


@pytest.mark.parametrize("name, target, x, omega", [
    ("dumbbell", "pins", 2.6, 0.0),
    ("square", "net", 2.7, -2.0),
])
def test_dumbbell_and_square_plans_satisfy_all_constraints(arm, name, target, x, omega):
    pl = planner(arm, name, target, x, mode="region")
    state = true_state(name, T0, omega=omega, batting_point=(0.4, 0.6))
    plan = pl.plan(state, at_rest(T0), T0)
    assert isinstance(plan, Plan), plan
    recheck(plan, pl, at_rest(T0))
    # the contact lies on the object's convex hull at its predicted pose
    o = plan.object_at_t_star
    r_o = plan.contact_point - o.position
    assert np.linalg.norm(r_o) <= pl.size + 1e-12


def test_torque_check_on_passes_the_demo_swing_and_fails_under_tiny_limits(arm):
    from dataclasses import replace

    from wambat.planning import NoPlan, Reason

    pl = planner(arm, mode="region", torque_check=True)
    plan = pl.plan(true_state("pingpong", T0), at_rest(T0), T0)
    assert isinstance(plan, Plan), plan
    weak = replace(arm.config, joints=tuple(replace(j, torque=(-1.0, 1.0))
                                            for j in arm.config.joints))
    from wambat.model.arm import load_arm

    pl_weak = planner(load_arm(weak), mode="region", torque_check=True, max_tries=1)
    result = pl_weak.plan(true_state("pingpong", T0), at_rest(T0), T0)
    assert isinstance(result, NoPlan) and result.reason is Reason.NO_TRAJECTORY
    assert "exceed" in result.detail


def test_ruckig_generator_plans_a_state_that_passes_every_check(arm):
    """The generator is pluggable: ruckig's reachable sets and trajectories (the MPC works
    too but takes tens of seconds per cycle: see docs/planner.md)."""
    pl = planner(arm, mode="region", generator="ruckig")
    plan = pl.plan(true_state("pingpong", T0), at_rest(T0), T0)
    assert isinstance(plan, Plan), plan
    assert plan.trajectory.generator == "ruckig"
    # ruckig meets its limits to its own numerical precision: 1.1e-6 rad/s² of Ψ2's 120
    # measured here, i.e. 1e-8 of the range
    recheck(plan, pl, at_rest(T0), limit_tol=1e-7)


def test_replanner_keeps_the_running_trajectories_between_frames(arm):
    """Algorithm 1's loop: a plan switches in; a frame without a plan keeps it; the arm's
    state at the next switch time comes from the running plan; the loop ends at t*."""
    from wambat.planning import NoPlan, Replanner

    pl = planner(arm, mode="region")
    loop = Replanner(pl, (0.0, 1.6))
    first = loop.cycle(true_state("pingpong", T0), T0)
    assert isinstance(first, Plan) and loop.running is first.trajectory
    t1 = T0 + 1 / 142
    bad = true_state("pingpong", t1)
    bad = type(bad)(t=t1, position=bad.position, velocity=bad.velocity, converged=False)
    assert isinstance(loop.cycle(bad, t1), NoPlan)
    assert loop.running is first.trajectory                  # kept (line 20)
    t2 = T0 + 2 / 142
    arm_t2 = loop.arm_at(t2)
    second = loop.cycle(true_state("pingpong", t2), t2)
    assert isinstance(second, Plan)
    recheck(second, pl, arm_t2)
    assert len(loop.history) == 3 and not loop.finished(t2)
    assert loop.finished(second.t_star)


def test_the_scalar_quartic_plan_equals_the_generators(arm):
    """`_quartic_one` (the planner's path for the chosen state) against `generator.plan`:
    the same coefficients, ok and violation flags on 400 random states of both joints."""
    from wambat.planning.planner import _quartic_one
    from wambat.trajectory import StartState, Terminal

    pl = planner(arm, "pingpong")
    rng = np.random.default_rng(42)
    seen = set()
    for _ in range(200):
        for lim in pl.limits:
            start = StartState(angle=float(rng.uniform(*lim.angle)),
                               velocity=float(rng.uniform(*lim.velocity) * 0.5),
                               acceleration=float(rng.uniform(*lim.acceleration) * 0.5))
            term = Terminal(float(rng.uniform(*lim.angle)), float(rng.uniform(*lim.velocity)))
            tau = float(rng.uniform(0.05, 0.6))
            fast = _quartic_one(pl.generator, start, term, tau, lim)
            ref = pl.generator.plan(start, term, tau, lim)
            assert np.allclose(fast.coefficients, ref.coefficients, rtol=1e-14, atol=0)
            assert bool(fast.ok) == bool(ref.ok) and int(fast.reason) == int(ref.reason)
            seen.add(int(ref.reason))
    assert 0 in seen and len(seen) >= 3          # feasible and several kinds of violation
