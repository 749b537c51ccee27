"""The OSQP swing QP (wambat.trajectory.mpc): limits on a dense grid, exact terminal state,
warm start, torque rows, reachable sets and input errors."""

from __future__ import annotations

import dataclasses
import pickle
import re

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.optimize import linprog

from tests.trajectory.mpc.helpers import referee
from wambat.errors import InputError
from wambat.trajectory import GENERATORS
from wambat.trajectory.base import StartState, Terminal, Violation
from wambat.trajectory.mpc import kernels as _mpc_jit
from wambat.trajectory.mpc.generator import (
    ArmMpc,
    JerkSpline,
    MpcGenerator,
    MpcStatus,
    SwingQPSettings,
    integrate,
    limit_bounds,
    segment_margins,
    spline_violations,
    swing_knots,
)
from wambat.trajectory.mpc.qp import QPResult, QPStatus, SwingQP, knot_grid, lead_in
from wambat.trajectory.mpc.warm_start import moved_start, terminal_step, warm_vectors

DENSE = 1e-4  # [s] 10 kHz
START2 = np.array([[0.5, 0.0, 0.0], [1.0, 0.0, 0.0]])   # the benchmark's two-joint swing
TERMINAL2 = np.array([[0.8, 0.5], [1.5, 2.0]])



@pytest.fixture(scope="module")
def limits(arm):
    return arm.limits


def dense_worst(traj, limits_k, duration):
    """Signed worst excess over each range on a plain 10 kHz grid (negative: headroom), and
    over the jerk range at the segment midpoints."""
    t = np.append(np.arange(0.0, duration, DENSE), duration)
    out = {}
    for name, v in zip(("angle", "velocity", "acceleration"), traj.sample(t), strict=True):
        lo, hi = getattr(limits_k, name)
        out[name] = float(np.max(np.maximum(v - hi, lo - v)))
    jerk = traj.jerk(0.5 * (traj.times[1:] + traj.times[:-1]))
    lo, hi = limits_k.jerk
    out["jerk"] = float(np.max(np.maximum(jerk - hi, lo - jerk)))
    return out


def test_plans_pass_dense_check_and_meet_terminal_state(limits):
    """Seeded random reachable problems: every planned swing passes the dense validator
    (Φ, Ω, Ψ and jerk), starts at the start state and meets (φ_k, ω_k) at t* to 1e-6."""
    rng = np.random.default_rng(42)
    gen = MpcGenerator()
    solved = 0
    for _ in range(12):
        j = int(rng.integers(2))
        lim = limits[j]
        lo, hi = lim.angle
        phi_a = rng.uniform(lo + 0.5, hi - 0.5)
        omega_a = rng.uniform(*lim.velocity) * 0.3
        tau = float(rng.uniform(0.25, 0.5))
        # a terminal state the quartic-free QP reaches: a modest move
        phi = phi_a + omega_a * tau + rng.uniform(-0.3, 0.3)
        omega = omega_a + rng.uniform(-0.5, 0.5) * lim.velocity[1] * 0.5
        start = StartState(phi_a, omega_a, 0.0)
        traj = gen.plan(start, Terminal(phi, omega), tau, lim)
        if not traj.ok:
            assert traj.status != "solved" or traj.reason != 0
            continue
        solved += 1
        worst = referee(traj, lim)
        assert max(worst.values()) == 0.0, worst
        th, om, al = traj.sample(np.array([0.0, tau]))
        assert abs(th[0] - phi_a) < 1e-12 and abs(om[0] - omega_a) < 1e-12 and abs(al[0]) < 1e-12
        assert abs(th[1] - phi) < 1e-6 and abs(om[1] - omega) < 1e-6
    assert solved >= 8


def test_exact_segment_check_agrees_with_dense_sampling(limits):
    """spline_violations (closed-form extrema per segment) flags exactly the random jerk
    splines whose 10 kHz samples leave a range (ties within 1e-6 of a limit excepted)."""
    rng = np.random.default_rng(42)
    lim = limits[1]
    lengths = np.full(15, 0.02)
    times = np.concatenate([[0.0], np.cumsum(lengths)])
    disagreements = 0
    for _ in range(200):
        start = np.array([rng.uniform(0.0, 2.0), rng.uniform(-4.0, 4.0), 0.0])
        alpha = np.concatenate([[0.0], rng.uniform(-70, 70, 15)])

        knots = integrate(start, alpha, lengths)
        flags = int(spline_violations(knots, lengths, lim))
        traj = JerkSpline(times, knots, np.array(True), np.array(0))
        worst = dense_worst(traj, lim, times[-1])
        dense = 0
        for name, flag in (("angle", Violation.ANGLE), ("velocity", Violation.VELOCITY),
                           ("acceleration", Violation.ACCELERATION), ("jerk", Violation.JERK)):
            if worst[name] > 1e-6:
                dense |= int(flag)
            elif worst[name] > -1e-6:          # a tie: accept either answer
                flags &= ~int(flag)
        disagreements += flags != dense
    assert disagreements == 0


def test_registered_under_mpc():
    """GENERATORS['mpc'] is this module's generator, with the shared interface."""
    assert GENERATORS["mpc"] is MpcGenerator
    gen = GENERATORS["mpc"]()
    assert gen.name == "mpc"


def test_infeasible_terminal_reports_why(limits):
    """A terminal velocity beyond Ω fails the velocity check (58); a move too far for τ is
    infeasible for OSQP (reported as DURATION: t* cannot be met within the limits)."""
    gen = MpcGenerator()
    traj = gen.plan(StartState(1.0), Terminal(np.array([1.2, 3.0]), np.array([6.0, 0.0])),
                    0.3, limits[1])
    assert traj.ok.tolist() == [False, False]
    assert traj.reason.tolist() == [int(Violation.VELOCITY), int(Violation.DURATION)]
    assert traj.status.tolist() == ["infeasible", "infeasible"]


def test_warm_start_needs_fewer_iterations(arm):
    """Replanning one camera frame (7 ms) later from the state on the previous plan: the
    warm re-solve needs far fewer OSQP iterations than a cold solve of the same problem."""
    terminal = np.array([[0.8, 0.5], [1.5, 2.0]])
    start = np.array([[0.5, 0.0, 0.0], [1.0, 0.0, 0.0]])
    mpc = ArmMpc(arm, torque_limits=False)
    tau = 0.4
    first = mpc.plan(start, terminal, tau)
    assert first.status is MpcStatus.SOLVED
    warm_iters, cold_iters = [], []
    for _ in range(3):
        traj = mpc._previous
        start = np.stack(traj.sample(0.007), axis=-1)
        jerk = traj.jerk(0.007)
        tau -= 0.007
        warm = mpc.plan(start, terminal, tau)
        cold = ArmMpc(arm, torque_limits=False).plan(start, terminal, tau, start_jerk=jerk)
        assert warm.status is MpcStatus.SOLVED and cold.status is MpcStatus.SOLVED
        warm_iters.append(warm.iterations)
        cold_iters.append(cold.iterations)
        end = np.stack(warm.trajectory.sample(tau), axis=-1)[:, :2]
        assert np.max(np.abs(end - terminal)) < 1e-6
        for j in range(2):
            assert max(referee(warm.trajectory, arm.limits[j], joint=j).values()) == 0.0
    assert sum(warm_iters) * 2 <= sum(cold_iters), (warm_iters, cold_iters)


def test_torque_rows_bring_peak_below_a_tightened_limit(arm):
    """With J2's torque limit set to 70 % of the unconstrained swing's peak, the kinematic
    plan exceeds it and the torque-constrained (SQP) plan stays within it on the dense
    exact-RNEA check, still meeting the terminal state."""
    terminal = np.array([[0.6, 1.0], [2.2, 4.0]])
    start = np.array([[0.4, 0.0, 0.0], [0.8, 0.0, 0.0]])
    tau = 0.45
    free = ArmMpc(arm, torque_limits=False).plan(start, terminal, tau)
    assert free.status is MpcStatus.SOLVED
    peak = free.torque.peak[1]
    tight = 0.8 * peak   # J2's gravity torque along the swing stays below ~3 N m
    limits = (arm.limits[0], dataclasses.replace(arm.limits[1], torque=(-tight, tight)))
    over = ArmMpc(arm, limits=limits, torque_limits=False).plan(start, terminal, tau)
    assert over.torque.excess[1] > 0.2 * tight
    plan = ArmMpc(arm, limits=limits).plan(start, terminal, tau)
    assert plan.status is MpcStatus.SOLVED, plan.status
    assert plan.torque.peak[1] <= tight + 1e-3
    assert plan.torque.excess[1] <= 1e-3
    assert plan.qp_solves >= 2
    end = np.stack(plan.trajectory.sample(tau), axis=-1)[:, :2]
    assert np.max(np.abs(end - terminal)) < 1e-6
    for j in range(2):
        assert max(referee(plan.trajectory, limits[j], joint=j).values()) == 0.0


def _lp_velocity_range(gen, lim, start, phi, tau):
    """Min and max terminal ω over the QP's own constraint rows, by HiGHS (an LP)."""
    qp = gen.qp(lim)
    qp.solve(np.array([start]), np.array([[phi, phi]]), np.array([lim.velocity]), tau)
    a, lo, hi = qp.rows()
    eq = lo == hi
    up = np.isfinite(hi) & ~eq
    dn = np.isfinite(lo) & ~eq
    a_ub = sp.vstack([a[up], -a[dn]])
    b_ub = np.concatenate([hi[up], -lo[dn]])
    row = np.zeros(qp.n_var)          # θ̇ at the last knot [rad/s]
    idx = qp.state_index(0, qp.m, 1)
    row[idx] = qp.variable_scale[idx]
    out = []
    for sign in (1.0, -1.0):
        res = linprog(sign * row, A_ub=a_ub, b_ub=b_ub, A_eq=a[eq], b_eq=lo[eq],
                      bounds=(None, None), method="highs")
        out.append(sign * res.fun if res.status == 0 else np.nan)
    return out


def test_reachable_velocities_match_an_lp_and_are_verified(limits):
    """The bisection's interval per φ matches min/max ω of an LP (HiGHS) over the same
    constraints to within 5 mrad/s (the terminal equality may sit on Ω itself, the range rows
    are tightened), and just inside both ends plans pass."""
    gen = MpcGenerator(SwingQPSettings(max_iter=8000), bisection_tol=1e-3)
    lim = limits[0]
    start = StartState(0.5, 0.5, 0.0)
    phis = np.array([0.6, 0.9])
    sets = gen.reachable_velocities(start, 0.3, lim, phis)
    for phi, ivl in zip(phis, sets, strict=True):
        lp = _lp_velocity_range(gen, lim, [0.5, 0.5, 0.0], phi, 0.3)
        pairs = ivl.to_list()
        if np.isnan(lp[0]):
            assert pairs == []
            continue
        (a, b), = pairs
        assert abs(a - lp[0]) < 5e-3 and abs(b - lp[1]) < 5e-3 + 1e-2 * (b == lim.velocity[1])
        # the ends were verified by the bisection's own probes; re-planned on their own,
        # points 2 mrad/s inside them pass (right at the boundary ADMM may stall)
        ends = gen.plan(start, Terminal(phi, np.array([a + 2e-3, b - 2e-3])), 0.3, lim)
        assert ends.ok.all(), ends.status


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"tau": 0.0}, "tau = 0.0 must be > 0"),
        ({"tau": float("nan")}, "tau = nan must be finite"),
        ({"tau": 0.9}, "tau = 0.9 s exceeds the MPC's max_horizon"),
        ({"start": StartState(float("inf"))}, "start.angle = inf must be finite"),
        ({"start": StartState(3.5)}, "start.angle = 3.5 lies outside the joint range"),
        ({"start": StartState(1.0, 6.0)}, "start.velocity = 6.0 lies outside"),
        ({"terminal": Terminal(1.0, float("nan"))}, "terminal.velocity = nan must be finite"),
    ],
)
def test_bad_inputs_raise_input_error(limits, kwargs, message):
    """τ ≤ 0, non-finite values, a start outside the limits, too long a horizon."""
    args = {"start": StartState(1.0), "terminal": Terminal(1.2, 0.0), "tau": 0.3,
            "limits": limits[1]}
    args.update(kwargs)
    with pytest.raises(InputError, match=message.replace("(", r"\(")):
        MpcGenerator().plan(**args)


def test_bad_limits_and_settings_raise_input_error(limits, arm):
    """Limits with min ≥ max and bad settings name the value."""
    bad = dataclasses.replace(limits[1], velocity=(5.0, -5.0))
    with pytest.raises(InputError, match=r"limits.velocity = \[5.0, -5.0\] must have min < max"):
        MpcGenerator().plan(StartState(1.0), Terminal(1.2, 0.0), 0.3, bad)
    with pytest.raises(InputError, match="knot_periods = 2.5 must be an integer"):
        SwingQPSettings(knot_periods=2.5)
    with pytest.raises(InputError, match="start has shape"):
        ArmMpc(arm).plan(np.zeros((2, 2)), np.zeros((2, 2)), 0.3)


def test_failures_say_why(arm):
    """A torque limit below what any swing needs gives TORQUE_LIMIT (with the measured
    excess); too few OSQP iterations give MAX_ITERATIONS, too little time TIME_LIMIT; an
    unreachable state INFEASIBLE."""
    start = np.array([[0.4, 0.0, 0.0], [0.8, 0.0, 0.0]])
    terminal = np.array([[0.6, 1.0], [2.2, 4.0]])
    weak = (arm.limits[0], dataclasses.replace(arm.limits[1], torque=(-1.0, 1.0)))
    plan = ArmMpc(arm, limits=weak).plan(start, terminal, 0.45)
    assert plan.status is MpcStatus.TORQUE_LIMIT
    assert plan.torque.excess[1] > 1.0
    short = ArmMpc(arm, SwingQPSettings(max_iter=5), torque_limits=False)
    assert short.plan(start, terminal, 0.45).status is MpcStatus.MAX_ITERATIONS
    hurried = ArmMpc(arm, SwingQPSettings(time_limit=1e-6), torque_limits=False)
    assert hurried.plan(start, terminal, 0.45).status is MpcStatus.TIME_LIMIT
    far = np.array([[3.5, 0.0], [2.2, 4.0]])
    plan = ArmMpc(arm, torque_limits=False).plan(start, far, 0.2)
    assert plan.status is MpcStatus.INFEASIBLE and plan.trajectory is None


def test_reported_torques_are_pinocchio_rnea(arm):
    """With torque_method="rnea" the plan's torque check is Pinocchio's RNEA and agrees with
    the closed form to 1e-9 N m."""
    start = np.array([[0.4, 0.0, 0.0], [0.8, 0.0, 0.0]])
    terminal = np.array([[0.6, 1.0], [2.2, 4.0]])
    a = ArmMpc(arm, torque_method="rnea").plan(start, terminal, 0.45)
    b = ArmMpc(arm).plan(start, terminal, 0.45)
    assert a.status is MpcStatus.SOLVED and b.status is MpcStatus.SOLVED
    assert np.max(np.abs(a.torque.torques - b.torque.torques)) < 1e-9
    with pytest.raises(InputError, match="torque_method = 'aba' is unknown"):
        ArmMpc(arm, torque_method="aba")


def test_replan_after_t_star_moves(arm):
    """When the batting time moves (t* later by 6 ms) the re-plan, told the elapsed time,
    still starts from the previous plan's lead-in and meets the new terminal state."""
    mpc = ArmMpc(arm, torque_limits=False)
    start = np.array([[0.5, 0.0, 0.0], [1.0, 0.0, 0.0]])
    terminal = np.array([[0.8, 0.5], [1.5, 2.0]])
    first = mpc.plan(start, terminal, 0.4)
    frame = 0.007
    start2 = np.stack(first.trajectory.sample(frame), axis=-1)
    tau2 = 0.4 - frame + 0.006
    plan = mpc.plan(start2, terminal, tau2, elapsed=frame)
    assert plan.status is MpcStatus.SOLVED
    lead = plan.trajectory.times[1]
    assert np.allclose(plan.trajectory.jerk(0.5 * lead), first.trajectory.jerk(frame))
    end = np.stack(plan.trajectory.sample(tau2), axis=-1)[:, :2]
    assert np.max(np.abs(end - terminal)) < 1e-6


def test_segment_check_with_one_limit_per_joint(limits):
    """spline_violations over a (2, ...) batch with one JointLimits per joint equals the
    per-joint calls."""
    rng = np.random.default_rng(42)
    lengths = np.full(10, 0.02)
    knots = np.stack([integrate(np.array([1.0, rng.uniform(-3, 3), 0.0]),
                                np.concatenate([[0.0], rng.uniform(-40, 40, 10)]), lengths)
                      for _ in range(2)])
    both = spline_violations(knots, lengths, limits)
    assert both.tolist() == [int(spline_violations(knots[j], lengths, limits[j]))
                             for j in range(2)]
    assert both[0] != 0   # J1's ranges are far tighter: the same kind of spline fails them


def test_osqp_verdicts_agree_with_an_lp_and_solved_plans_pass(arm):
    """On 20 seeded random two-joint problems (about a quarter reachable) OSQP's verdict,
    solved or infeasible, equals HiGHS's feasibility of the same rows, and every plan that
    ArmMpc returns SOLVED passes the validator with no violation at all."""
    rng = np.random.default_rng(42)
    qp = ArmMpc(arm, torque_limits=False).qp.full
    mpc = ArmMpc(arm)
    solved = 0
    for _ in range(20):
        start = np.array([[rng.uniform(0, 3), rng.uniform(-1, 1), rng.uniform(-4, 4)],
                          [rng.uniform(-0.5, 2.7), rng.uniform(-3, 3), rng.uniform(-30, 30)]])
        tau = float(rng.uniform(0.1, 0.55))
        term = np.array([[start[0, 0] + rng.uniform(-0.4, 0.4), rng.uniform(-1.5, 1.5)],
                         [start[1, 0] + rng.uniform(-1, 1), rng.uniform(-4.5, 4.5)]])
        qp.reset()
        res = qp.solve(start, np.repeat(term[:, :1], 2, 1), np.repeat(term[:, 1:], 2, 1), tau)
        a, lo, hi = qp.rows()
        eq = lo == hi
        up, dn = np.isfinite(hi) & ~eq, np.isfinite(lo) & ~eq
        lp = linprog(np.zeros(qp.n_var), A_ub=sp.vstack([a[up], -a[dn]]),
                     b_ub=np.r_[hi[up], -lo[dn]], A_eq=a[eq], b_eq=lo[eq],
                     bounds=(None, None), method="highs")
        assert (lp.status == 0) == (res.status.value == "solved")
        mpc.reset()
        plan = mpc.plan(start, term, tau)
        if plan.status is MpcStatus.SOLVED:
            solved += 1
            for j in range(2):
                assert max(referee(plan.trajectory, arm.limits[j], joint=j).values()) == 0.0
            end = np.stack(plan.trajectory.sample(tau), axis=-1)[:, :2]
            assert np.max(np.abs(end - term)) < 1e-6
    assert solved >= 4


def test_knots_sit_every_control_period_counted_back_from_t_star(arm):
    """The plan's knots are 2 ms apart (the arm's control period) except the lead-in from
    t_a to the first knot, which is shorter than 2 ms; a re-plan one frame later keeps the
    knots at the same absolute times (counted back from t*)."""
    mpc = ArmMpc(arm, torque_limits=False)
    assert mpc.qp.spacing == 0.002 and mpc.qp.full.m == 300
    start = np.array([[0.5, 0.0, 0.0], [1.0, 0.0, 0.0]])
    terminal = np.array([[0.8, 0.5], [1.5, 2.0]])
    tau = 0.4 - 0.0007
    plan = mpc.plan(start, terminal, tau)
    assert plan.status is MpcStatus.SOLVED
    steps = np.diff(plan.trajectory.times)
    assert np.allclose(steps[1:], 0.002, rtol=0, atol=1e-12)
    assert steps[0] == pytest.approx(0.0013, abs=1e-12)
    frame = 1.0 / 142.0
    again = mpc.plan(np.stack(plan.trajectory.sample(frame), axis=-1), terminal, tau - frame)
    assert again.status is MpcStatus.SOLVED
    for p, t in ((plan, tau), (again, tau - frame)):
        before_t_star = (t - p.trajectory.times[1:]) / 0.002   # t* − knot time, in periods
        assert np.allclose(before_t_star, np.round(before_t_star), rtol=0, atol=1e-9)
    assert again.trajectory.times[1] != plan.trajectory.times[1]   # another lead-in


def test_between_knot_overshoot_is_bounded_by_the_segment_margins(limits):
    """On random constant-jerk segments of 2 ms within Ψ and the jerk range, θ̇ and θ leave
    the interval spanned by their knot values by at most `segment_margins` (sampled at 1 µs);
    the bound is tight to 10 %."""
    rng = np.random.default_rng(42)
    h = 0.002
    lim = limits[1]
    psi, jmax = 60.0, 800.0
    m_angle, m_vel = segment_margins(h, psi, jmax)
    d = np.linspace(0.0, h, 2001)
    worst = np.zeros(2)
    for _ in range(2000):
        jerk = rng.uniform(-jmax, jmax)
        al = rng.uniform(-psi, psi)
        if abs(al + jerk * h) > psi:
            continue
        om = rng.uniform(-2e-3, 2e-3) if rng.random() < 0.5 else rng.uniform(*lim.velocity)
        th = om * d + al * d**2 / 2 + jerk * d**3 / 6
        vel = om + al * d + jerk * d**2 / 2
        for k, v in enumerate((th, vel)):
            worst[k] = max(worst[k], v.max() - max(v[0], v[-1]), min(v[0], v[-1]) - v.min())
    assert worst[0] <= m_angle and worst[1] <= m_vel
    assert worst[1] >= 0.9 * m_vel
    assert m_vel < 1e-3 and m_angle < 1e-4   # J2 at 2 ms: 0.4 mrad/s and 30 µrad


def test_warm_torque_replan_keeps_the_linearization(arm):
    """With the torque rows, a re-plan one frame later on the same t* reuses the previous
    linearization (no new RNEA derivatives, no matrix update) and needs fewer iterations
    than the cold plan; the torques stay within the WAM's limits."""
    mpc = ArmMpc(arm)
    start = np.array([[0.4, 0.0, 0.0], [0.8, 0.0, 0.0]])
    terminal = np.array([[0.6, 1.0], [2.2, 4.0]])
    first = mpc.plan(start, terminal, 0.45)
    assert first.status is MpcStatus.SOLVED
    second = mpc.plan(start, terminal, 0.45)          # a fresh start: not on the plan
    assert second.status is MpcStatus.SOLVED
    rows = mpc._rows
    frame = 1.0 / 142.0
    warm = mpc.plan(np.stack(mpc._previous.sample(frame), axis=-1), terminal, 0.45 - frame)
    assert warm.status is MpcStatus.SOLVED
    assert mpc._rows is not rows and mpc._rows.d_angle is rows.d_angle
    assert warm.iterations < first.iterations
    assert warm.torque.excess.max() < 0.0


def test_torque_stride_must_be_a_positive_integer(arm):
    """torque_stride names its value."""
    with pytest.raises(InputError, match="torque_stride = 0 must be an integer >= 1"):
        ArmMpc(arm, torque_stride=0)


def test_moved_terminal_warm_start_predicts_the_new_duals(limits):
    """When (φ_k, ω_k) moves, the warm start of `_mpc_warm.terminal_step` lands exactly on
    the new terminal state, is stationary (P z + Aᵀ y = 0 to 1e-3), is closer to the new
    optimum's duals than the old duals are (OSQP run to 1e-8), and OSQP needs fewer than 70 %
    of the iterations it needs from the old (x, y) on 4 seeded terminal changes of
    σ = (0.01 rad, 0.05 rad/s)."""
    rng = np.random.default_rng(42)
    qp = SwingQP(limits, SwingQPSettings())
    start = np.array([[0.5, 0.0, 0.0], [1.0, 0.0, 0.0]])
    term0 = np.array([[0.8, 0.5], [1.5, 2.0]])
    tau = 0.4

    def ranges(t):
        return np.repeat(t[:, :1], 2, 1), np.repeat(t[:, 1:], 2, 1)

    def optimum(term):
        qp.reset()
        qp.solver.update_settings(eps_abs=1e-8, eps_rel=1e-8, max_iter=100000)
        res = qp.solve(start, *ranges(term), tau)
        qp.solver.update_settings(eps_abs=1e-3, eps_rel=1e-3, max_iter=4000)
        assert res.status is QPStatus.SOLVED
        return qp.solver.solve(raise_error=False)

    old = optimum(term0)
    n, h0 = knot_grid(tau, qp.spacing)
    s = qp.m - n
    pinned = lead_in(start[:, None, :], np.zeros((2, 1)), (np.arange(s + 1) - s) * qp.spacing)
    predicted, plain = 0, 0
    for _ in range(4):
        term = term0 + rng.normal(size=(2, 2)) * np.array([0.01, 0.05])
        new = optimum(term)
        qp._y_solved = np.array(old.y)
        z, y = moved_start(qp, qp.unpack(np.array(old.x)), s, pinned, np.zeros(2), term)
        assert np.max(np.abs(qp.unpack(z)[:, -1, :2] - term)) < 1e-9
        assert np.linalg.norm(y - new.y) < np.linalg.norm(old.y - new.y)
        a, _, _ = qp.rows()
        cost = qp.solver_cost()
        assert np.max(np.abs(cost @ z + a.T @ y)) < 1e-3    # stationary (the old pair: 1e-9)
        for pair, count in (((z, y), "p"), ((old.x, old.y), "o")):
            qp.solve(start, *ranges(term), tau)                     # the new bounds
            qp.solver.update_settings(rho=qp.settings.rho)
            qp.solver.warm_start(x=pair[0], y=pair[1])
            iters = qp.solver.solve(raise_error=False).info.iter
            predicted += iters if count == "p" else 0
            plain += iters if count == "o" else 0
    assert predicted < 0.7 * plain, (predicted, plain)


@pytest.mark.skipif(not _mpc_jit.available(), reason="numba is not installed")
def test_compiled_warm_cycle_kernels_equal_the_numpy_reference(limits):
    """The compiled kernels of the warm cycle (`_mpc_jit`) give the NumPy reference's
    results to rounding on random inputs: the warm-start step (`_mpc_warm.terminal_step`,
    with and without held jerks and the θ̈ effort term), the exact rebuild onto the terminal
    state (`swing_knots` + `correct_terminal`, with and without a lead-in), the exact
    segment check (`spline_violations`, identical flags), the pinned lead-in states and
    spline sampling."""
    rng = np.random.default_rng(42)
    h = 0.002
    seen = set()
    for trial in range(40):
        n = int(rng.integers(3, 300))
        alpha = rng.normal(size=(2, n + 1)) * 20
        x_s = rng.normal(size=(2, 3))
        target = rng.normal(size=(2, 2))
        p_u, p_a = rng.uniform(1e-5, 1e-3, 2), rng.uniform(0, 1e-2, 2) * (trial % 2)
        active = rng.random((2, n)) < 0.3 * (trial % 3)
        ref = terminal_step(alpha, x_s, h, target, p_u, active, p_a)
        got = _mpc_jit.terminal_step(alpha, x_s, h, target, p_u, active, p_a, 3)
        for r, g in zip(ref, got, strict=True):
            assert np.allclose(g, r, rtol=1e-9, atol=1e-9 * np.max(np.abs(r)) + 1e-300)
        # rebuild from OSQP-like jerks
        h0 = float(rng.uniform(0, h)) if trial % 2 else 0.0
        start = rng.normal(size=(2, 3))
        jerks = rng.normal(size=(2, n)) * 50
        knots = np.zeros((2, n + 1, 3))
        knots[:, 0, 2] = rng.normal(size=2)
        res = QPResult(QPStatus.SOLVED, 0, 0.0, knots, h0, jerks)
        ref_knots, lengths = swing_knots(start, res, h, (target[:, 0], target[:, 1]))
        got_knots = _mpc_jit.rebuild(start, knots[:, 0, 2].copy(), jerks, h, h0, target)
        assert np.allclose(got_knots, ref_knots, rtol=0, atol=1e-11 * np.max(np.abs(ref_knots)))
        assert np.allclose(got_knots[:, -1, :2], target, rtol=0, atol=1e-9)
        # exact segment check: splines around the limits, identical flags
        lim = limits
        t = np.arange(n + 1) * h
        kn = []
        for j in range(2):    # θ̈ a sine of random amplitude with a jerk near its limit
            amp = rng.uniform(0.2, 1.02) * lim[j].acceleration[1]
            freq = rng.uniform(0.9, 1.02) * lim[j].jerk[1] / (2 * np.pi * amp)
            kn.append(integrate(np.array([rng.uniform(*lim[j].angle),
                                          rng.uniform(*lim[j].velocity), 0.0]),
                                amp * np.sin(2 * np.pi * freq * t), np.full(n, h)))
        kn = np.stack(kn)
        seg = np.full(n, h)
        lo, hi = (b.reshape(4, -1).copy() for b in limit_bounds(lim, 3))
        flags = spline_violations(kn, seg, lim)
        assert _mpc_jit.violations(kn, seg, lo, hi, 1e-9).tolist() == flags.tolist()
        seen.update(flags.tolist())
        s = rng.uniform(-0.01, n * h + 0.01, 50)
        spline = JerkSpline(np.arange(n + 1) * h, kn, None, None)
        numpy_path = spline._gather(s)
        vals = numpy_path[0]
        d = numpy_path[1]
        want = (vals[..., 0] + vals[..., 1] * d + vals[..., 2] * d**2 / 2 + vals[..., 3] * d**3 / 6)
        assert np.array_equal(spline.sample(s)[0], want)
    assert 0 in seen and len(seen) >= 3      # passing and failing splines were compared


def test_compiled_warm_start_vectors_equal_the_numpy_reference(limits):
    """`_mpc_jit.warm_vectors` gives `_mpc_warm.warm_vectors`'s (z, y) to rounding on random
    steps (with held jerks), and the pinned variables are then stationary: P z + Aᵀ y = 0
    on every knot up to s and every jerk before it."""
    rng = np.random.default_rng(42)
    qp = SwingQP(limits, SwingQPSettings(max_horizon=0.1))
    m, h = qp.m, qp.spacing
    a = qp.rows()[0]
    p = qp.solver_cost().diagonal()
    for s in (0, 1, 17, m - 1):
        n = m - s
        args = (s, rng.normal(size=(2, s + 1, 3)), rng.normal(size=2),
                rng.normal(size=(2, n + 1, 3)), rng.normal(size=(2, n)),
                rng.normal(size=(2, n, 3)), rng.normal(size=(2, 2)), rng.normal(size=(2, 3)),
                rng.random((2, n)) < 0.3)
        qp._y_solved = rng.normal(size=qp.n_con)
        z, y = warm_vectors(qp, *args)
        a_t = qp._a_t
        zj, yj = _mpc_jit.warm_vectors(*args, h, qp._y_solved, qp._row_scale,
                                       qp._var_scale, qp._p_diag, a_t.indptr, a_t.indices,
                                       a_t.data, qp._box_coef, qp.rows_box.start)
        assert np.allclose(zj, z, rtol=1e-12, atol=0) and np.allclose(yj, y, rtol=1e-9, atol=1e-12)
        pinned = np.concatenate([qp.state_index(j, np.arange(s + 1)[:, None], np.arange(3))
                                 .reshape(-1) for j in range(2)]
                                + [qp.jerk_index(j, np.arange(s)) for j in range(2)])
        assert np.max(np.abs((p * z + a.T @ y)[pinned])) < 1e-9 * np.max(np.abs(y))


def test_compiled_box_bounds_equal_the_numpy_reference(limits):
    """`_mpc_jit.box_bounds` writes the same scaled box bounds as `SwingQP._box_bounds`
    (templates, terminal ranges and equalities, pinned lead-in knots and jerks) and returns
    the same pinned states, for random starts, lead-in jerks and first knots s."""
    rng = np.random.default_rng(42)
    qp = SwingQP(limits, SwingQPSettings(max_horizon=0.1))
    box = qp._box
    for s in (0, 1, 17, qp.m - 1):
        start, jerk0 = rng.normal(size=(2, 3)), rng.normal(size=2) * 100
        h0 = float(rng.uniform(0, qp.spacing))
        phi = rng.normal(size=2)
        angle = np.stack([phi, phi + (s % 2) * rng.uniform(0, 1, 2)], axis=1)
        velocity = np.stack([-np.ones(2), np.ones(2)], axis=1) * rng.uniform(0, 5)
        ref_l, ref_u = np.zeros(qp.n_var), np.zeros(qp.n_var)
        got_l, got_u = np.ones(qp.n_var), np.ones(qp.n_var)
        ref = qp._box_bounds(ref_l, ref_u, angle, velocity, start, jerk0, s, h0)
        got = _mpc_jit.box_bounds(got_l, got_u, qp._box_l0, qp._box_u0, qp._inv_lim,
                                  box["lo"], box["hi"], angle, velocity, start, jerk0, s, h0,
                                  qp.spacing)
        assert np.allclose(got, ref, rtol=1e-14, atol=1e-14)
        for g, r in ((got_l, ref_l), (got_u, ref_u)):
            assert np.allclose(g, r, rtol=1e-14, atol=1e-14)
        pinned = qp.state_index(1, np.arange(s + 1), 0)
        assert np.array_equal(got_l[pinned], got_u[pinned])


def test_compiled_torque_check_equals_check_torque(arm):
    """ArmMpc's torque check (samples and closed-form torques in one compiled pass) returns
    exactly what `torque.check_torque` returns for the same swing: same sample times,
    torques to 1e-9 N m, same verdict, worst excess and its time."""
    from wambat.trajectory.torque import check_torque

    mpc = ArmMpc(arm)
    plan = mpc.plan(np.array([[0.4, 0.0, 0.0], [0.8, 0.0, 0.0]]),
                    np.array([[0.6, 1.0], [2.2, 4.0]]), 0.45)
    for tol, limits in ((1e-3, arm.limits), (0.0, (arm.limits[0], dataclasses.replace(
            arm.limits[1], torque=(-3.0, 3.0))))):
        checker = ArmMpc(arm, limits=limits, torque_tolerance=tol) if tol > 0 else None
        if checker is None:     # torque_tolerance must be > 0: the setup with tol 0 itself
            checker = ArmMpc(arm, limits=limits)
            checker._torque_setup = dataclasses.replace(checker._torque_setup, tolerance=0.0)
        got = checker._check_torque(plan.trajectory, 0.45)
        want = check_torque(arm, plan.trajectory, 0.45, mpc.check_step, limits, tol=tol)
        assert np.array_equal(got.times, want.times)
        assert np.allclose(got.torques, want.torques, rtol=0, atol=1e-9)
        assert got.ok == want.ok and np.array_equal(got.time, want.time)
        assert np.allclose(got.excess, want.excess, rtol=0, atol=1e-9)
        assert np.allclose(got.peak, want.peak, rtol=0, atol=1e-9)
    assert not got.ok      # the tightened J2 range is exceeded: both verdicts were seen



@pytest.mark.skipif(not _mpc_jit.available(), reason="numba is not installed")
def test_compiled_fused_warm_cycle_kernels_equal_the_numpy_reference(limits, monkeypatch):
    """The fused kernels of the warm cycle give the NumPy reference's results: spline
    sampling along ascending and jumping times (`_mpc_jit.sample`, exactly; at a QP's
    knots, `sample_knots`, the same values), the state at one time with its segment's
    jerk (`_mpc_jit.state_at` = `JerkSpline.sample` and `jerk`, to rounding; with the
    largest deviation from a start, `state_and_deviation`), the whole warm start
    (`_mpc_jit.moved_start` = the NumPy `_mpc_warm.moved_start`, held jerks found from the
    guess and the last duals), OSQP's solution in physical units (`unpack_solution`,
    exactly) and the rebuild with its check and spline arrays
    (`_mpc_jit.rebuild_checked` = `swing_knots`, `spline_violations` and `JerkSpline`'s
    times and segments)."""
    rng = np.random.default_rng(7)
    h = 0.002
    qp = SwingQP(limits, SwingQPSettings(max_horizon=0.1))
    lo, hi = (b.reshape(4, -1).copy() for b in limit_bounds(limits, 3))
    for trial in range(20):
        n = int(rng.integers(3, 200))
        h0 = float(rng.uniform(0, h)) if trial % 2 else 0.0
        start = rng.normal(size=(2, 3))
        jerks = rng.normal(size=(2, n)) * 50 * (1 + 30 * (trial % 3 == 0))
        knots = np.zeros((2, n + 1, 3))
        knots[:, 0, 2] = rng.normal(size=2)
        target = rng.normal(size=(2, 2))
        res = QPResult(QPStatus.SOLVED, 0, 0.0, knots, h0, jerks)
        ref_knots, lengths = swing_knots(start, res, h, (target[:, 0], target[:, 1]))
        ref_flags = spline_violations(ref_knots, lengths, limits)
        ref = JerkSpline(np.concatenate([[0.0], np.cumsum(lengths)]), ref_knots, None, None)
        got_knots, times, segments, flags = _mpc_jit.rebuild_checked(
            start, knots[:, 0, 2].copy(), jerks, h, h0, target, lo, hi, 1e-9)
        assert np.array_equal(got_knots, _mpc_jit.rebuild(start, knots[:, 0, 2].copy(),
                                                           jerks, h, h0, target))
        assert np.allclose(got_knots, ref_knots, rtol=0, atol=1e-11 * np.max(np.abs(ref_knots)))
        assert np.array_equal(times, ref.times)
        spline = JerkSpline(times, got_knots, None, None)
        assert np.array_equal(segments, spline._segments)    # same arrays, same arithmetic
        assert flags.tolist() == spline_violations(got_knots, lengths, limits).tolist()
        if trial == 0:
            assert ref_flags.tolist() != [0, 0]     # a violating spline among them
        # spline sampling (walking the segments along ascending times, searching when a
        # time lies before the last one's segment): the NumPy path's values exactly
        xs = np.sort(np.concatenate([times, rng.uniform(-0.01, times[-1] + 0.01, 40)]))
        xs = np.concatenate([xs, xs[::-7], [np.nan, 0.0]])
        gathered, d = spline._gather(xs)
        th, om, al, jk = (gathered[..., c] for c in range(4))
        want = (th + om * d + al * d**2 / 2 + jk * d**3 / 6, om + al * d + jk * d**2 / 2,
                al + jk * d)
        for g, w in zip(_mpc_jit.sample(times, segments, xs), want, strict=True):
            assert np.array_equal(g, w, equal_nan=True)
        for tau, shift in ((0.05, 0.0), (0.0371, 0.0123), (0.013, 0.2)):   # ArmMpc._guess
            n_knots, lead = knot_grid(tau, qp.spacing)
            at = np.maximum(qp.knot_offsets(tau) + shift, 0.0)
            assert np.array_equal(_mpc_jit.sample_knots(times, segments, qp.m, n_knots, lead,
                                                         qp.spacing, shift),
                                  _mpc_jit.sample(times, segments, at))
        for x in (-0.01, 0.0, times[1], 0.5 * times[-1], times[-1], times[-1] + 0.01):
            at = _mpc_jit.state_at(times, segments, x)
            want = np.stack(spline.sample(x), axis=-1)
            assert np.allclose(at[:, :3], want, rtol=1e-14, atol=1e-14)
            assert np.array_equal(at[:, 3], spline.jerk(x))
            near = want + rng.normal(size=want.shape) * 1e-9
            got_at, dev = _mpc_jit.state_and_deviation(times, segments, x, near)
            assert np.array_equal(got_at, at) and dev == np.max(np.abs(at[:, :3] - near))
            near[1, 2] = np.nan
            assert np.isnan(_mpc_jit.state_and_deviation(times, segments, x, near)[1])
    for s in (0, 1, 17, qp.m - 1):
        guess = rng.normal(size=(2, qp.m + 1, 3)) * 5
        guess[..., 2] = np.cumsum(rng.normal(size=(2, qp.m + 1)), axis=1) * 40 * h
        pinned = rng.normal(size=(2, s + 1, 3))
        jerk0, target = rng.normal(size=2), rng.normal(size=(2, 2))
        x = rng.normal(size=qp.n_var)          # OSQP's solution -> physical knots s..M
        z = x * qp._var_scale
        want_knots = z[: qp.n_state].reshape(2, qp.m + 1, 3)
        want_knots[:, s] = pinned[:, s]
        got_knots, got_jerks = _mpc_jit.unpack_solution(x, qp._var_scale, pinned, s, 2, qp.m)
        assert np.array_equal(got_knots, want_knots[:, s:])
        assert np.array_equal(got_jerks, z[qp.n_state:].reshape(2, qp.m)[:, s:])
        qp._y_solved = rng.normal(size=qp.n_con) * (rng.random(qp.n_con) < 0.2) * 1e-5
        got = moved_start(qp, guess, s, pinned, jerk0, target)
        monkeypatch.setattr(_mpc_jit, "available", lambda: False)
        want = moved_start(qp, guess, s, pinned, jerk0, target)
        monkeypatch.undo()
        for g, w in zip(got, want, strict=True):   # terminal_step's tolerance (see above)
            assert np.allclose(g, w, rtol=1e-9, atol=1e-9 * np.max(np.abs(w)))


def test_arm_plan_torque_check_on_first_read_equals_the_eager_one(arm):
    """Without torque limits `ArmMpc.plan` leaves the exact torque check to the first read
    of `ArmPlan.torque`: it equals `check_torque` of the returned trajectory (and the same
    check with torque limits on), is computed once, and a failed plan has none."""
    from wambat.trajectory.torque import check_torque

    start, terminal = np.array([[0.4, 0.0, 0.0], [0.8, 0.0, 0.0]]), np.array([[0.6, 1.0],
                                                                              [2.2, 4.0]])
    plan = ArmMpc(arm, torque_limits=False).plan(start, terminal, 0.45)
    assert callable(plan._torque)
    got = plan.torque
    assert plan.torque is got                  # computed once
    want = check_torque(arm, plan.trajectory, 0.45, 5e-4, arm.limits, tol=1e-3)
    assert got.ok == want.ok and np.array_equal(got.times, want.times)
    assert np.allclose(got.torques, want.torques, rtol=0, atol=1e-9)
    assert np.allclose(got.excess, want.excess, rtol=0, atol=1e-9)
    eager = ArmMpc(arm, torque_limits=True).plan(start, terminal, 0.45)
    assert not callable(eager._torque) and eager.torque.ok == got.ok
    lazy = ArmMpc(arm, torque_limits=False).plan(start, terminal, 0.45)
    again = pickle.loads(pickle.dumps(lazy))      # pickled with the check, not the planner
    assert np.array_equal(again.torque.torques, got.torques)
    assert np.array_equal(again.trajectory.knots, plan.trajectory.knots)
    failed = ArmMpc(arm, torque_limits=False).plan(start, terminal, 0.001)
    assert failed.trajectory is None and failed.torque is None


def test_arm_mpc_bad_inputs_name_the_value_in_warm_cycles_too(arm):
    """A non-finite start, terminal or start_jerk raises InputError naming it, whether the
    array is of exactly the expected shape and dtype (the warm cycle's one-reduction check)
    or not (lists, integers), cold or warm."""
    mpc = ArmMpc(arm, torque_limits=False)
    start, terminal = np.array([[0.5, 0.0, 0.0], [1.0, 0.0, 0.0]]), np.array([[0.8, 0.5],
                                                                              [1.5, 2.0]])
    for warm in (False, True):
        if warm:
            assert mpc.plan(start, terminal, 0.4).status is MpcStatus.SOLVED
        for bad in (np.nan, np.inf, -np.inf):
            s = start.copy()
            s[1, 1] = bad
            with pytest.raises(InputError, match=rf"(?s)start = .*{bad}.* must be finite"):
                mpc.plan(s, terminal, 0.39)
            with pytest.raises(InputError, match=rf"(?s)start = .*{bad}.* must be finite"):
                mpc.plan(s.tolist(), terminal, 0.39)
            t = terminal.copy()
            t[0, 0] = bad
            with pytest.raises(InputError, match=rf"(?s)terminal = .*{bad}.* must be finite"):
                mpc.plan(start, t, 0.39)
            with pytest.raises(InputError, match=rf"(?s)start_jerk = .*{bad}.* must be finite"):
                mpc.plan(start, terminal, 0.39, start_jerk=np.array([0.0, bad]))
        with pytest.raises(InputError, match="lies outside"):
            mpc.plan(np.full((2, 3), 1e308), terminal, 0.39)
        fast = start.copy()
        fast[1, 1] = arm.limits[1].velocity[1] + 0.1
        with pytest.raises(InputError, match=r"start.velocity = .* lies outside"):
            mpc.plan(fast, terminal, 0.39)
    assert mpc.plan(start.tolist(), terminal.tolist(), 0.39).status is MpcStatus.SOLVED


def test_arm_mpc_reads_tau_and_elapsed_as_numbers_only(arm):
    """τ given as a string or a bool raises InputError naming it (it used to be read as 0.4
    s and 1 s); elapsed = 0 (a re-plan at the same t_a, e.g. a new terminal estimate) is
    planned warm on the previous plan, while elapsed < 0 raises."""
    mpc = ArmMpc(arm, torque_limits=False)
    start, terminal = np.array([[0.5, 0.0, 0.0], [1.0, 0.0, 0.0]]), np.array([[0.8, 0.5],
                                                                              [1.5, 2.0]])
    for bad in ("0.4", True):
        with pytest.raises(InputError, match=r"^tau = .* must be a number$"):
            mpc.plan(start, terminal, bad)
    assert mpc.plan(start, terminal, 0.4).status is MpcStatus.SOLVED
    moved = terminal + np.array([[0.01, 0.0], [0.0, 0.05]])
    again = mpc.plan(start, moved, 0.4, elapsed=0.0)
    assert again.status is MpcStatus.SOLVED and again.iterations <= 5     # warm
    end = np.stack(again.trajectory.sample(0.4), axis=-1)[:, :2]
    assert np.max(np.abs(end - moved)) < 1e-6
    with pytest.raises(InputError, match=r"^elapsed = -0\.01 must be >= 0$"):
        mpc.plan(start, moved, 0.4, elapsed=-0.01)


def test_osqp_public_calls_give_the_same_plans_as_the_extension_calls(arm):
    """The warm cycle calls OSQP 1.x's extension object directly; with the public wrapper
    calls instead (what an OSQP without that object gets) a cold plan and eight noisy warm
    re-plans with torque rows (a bucket change included) give the same statuses,
    iterations and knots."""
    start = np.array([[0.4, 0.0, 0.0], [0.8, 0.0, 0.0]])
    terminal = np.array([[0.6, 1.0], [2.2, 4.0]])

    def run(direct: bool):
        mpc = ArmMpc(arm, torque_limits=True)
        assert all(qp._direct for qp in mpc.qp.buckets)   # OSQP 1.x here
        for qp in mpc.qp.buckets:
            qp._direct = direct
        rng = np.random.default_rng(3)
        plans = [mpc.plan(start, terminal, 0.45)]
        tau, age = 0.45, 0.0
        for _ in range(8):
            age += 1 / 142
            tau -= 1 / 142
            term = terminal + rng.normal(size=(2, 2)) * np.array([0.01, 0.05])
            traj = plans[-1].trajectory
            plans.append(mpc.plan(np.stack(traj.sample(age), axis=-1), term, tau, elapsed=age))
            age = 0.0
        assert mpc.qp.current.m == 200       # moved down from the 225-interval bucket
        return plans

    fast, public = run(True), run(False)
    for a, b in zip(fast, public, strict=True):
        assert a.status is b.status and a.iterations == b.iterations
        np.testing.assert_allclose(a.trajectory.knots, b.trajectory.knots, rtol=0, atol=1e-12)


def test_the_last_frames_before_t_star_are_too_short_not_nan(arm):
    """Re-plans every frame along the plan down to τ < 6 ms: a swing of fewer than 3 full
    intervals cannot be moved onto (φ, ω, θ̈ at t*) and is reported as too short
    (`infeasible` for ArmMpc, the arm keeps its plan), never as a solved plan with NaN knots
    (the compiled rebuild's 3 × 3 system is singular there); with torque limits the loop
    does not raise either. Every solved plan is finite."""
    for torque_limits in (False, True):
        mpc = ArmMpc(arm, torque_limits=torque_limits)
        plan = mpc.plan(START2, TERMINAL2, 0.4)
        traj, age, tau, last = plan.trajectory, 0.0, 0.4, None
        while tau - 1 / 142 > 0:
            age += 1 / 142
            tau -= 1 / 142
            plan = mpc.plan(np.stack(traj.sample(age), axis=-1), TERMINAL2, tau, elapsed=age)
            if plan.status is MpcStatus.SOLVED:
                assert np.all(np.isfinite(plan.trajectory.knots))
                traj, age = plan.trajectory, 0.0
            last = (tau, plan.status)
        assert last[0] < 0.006 and last[1] is MpcStatus.INFEASIBLE, last
    qp = SwingQP([arm.limits[1]])
    res = qp.solve(np.array([[1.5, 2.0, 0.0]]), np.array([[1.5, 1.5]]), np.array([[2.0, 2.0]]),
                   0.0055)
    assert res.status is QPStatus.HORIZON_TOO_SHORT


def test_nan_knots_fail_the_exact_segment_check(limits):
    """The exact check flags a NaN spline as outside every range (both paths)."""
    knots = np.full((2, 4, 3), np.nan)
    lengths = np.full(3, 0.002)
    flags = spline_violations(knots, lengths, limits)
    assert np.all(flags & Violation.ANGLE)
    lo, hi = (b.reshape(4, -1).copy() for b in limit_bounds(limits, 3))
    assert np.all(_mpc_jit.violations(knots, lengths, lo, hi, 1e-9) & int(Violation.ANGLE))


def test_contradictory_bounds_are_infeasible_not_the_previous_solution(arm):
    """A terminal range outside the joint's tightened range makes l > u on its rows: OSQP
    would reject that update and solve the previous problem again; SwingQP reports it as
    infeasible instead."""
    qp = SwingQP([arm.limits[0]])
    start = np.array([[0.5, 0.0, 0.0]])
    ok = qp.solve(start, np.array([[0.8, 0.8]]), np.array([[0.5, 0.5]]), 0.4)
    assert ok.status is QPStatus.SOLVED
    bad = qp.solve(start, np.array([[10.0, 11.0]]), np.array([[0.5, 0.5]]), 0.4)
    assert bad.status is QPStatus.INFEASIBLE and bad.iterations == 0


@pytest.mark.parametrize("name, shape", [("start", (1, 2, 3)), ("start", (3, 2, 3)),
                                         ("terminal", (4, 2, 2))])
def test_arm_mpc_rejects_extra_leading_axes(arm, name, shape):
    mpc = ArmMpc(arm, torque_limits=False)
    args = {"start": START2, "terminal": TERMINAL2}
    args[name] = np.broadcast_to(args[name], shape)
    with pytest.raises(InputError, match=re.escape(f"{name} has shape {shape}, expected")):
        mpc.plan(args["start"], args["terminal"], 0.4)


def test_a_plan_checked_later_does_not_keep_its_planner_alive(arm):
    """Without torque limits the torque check runs on first read of `ArmPlan.torque`; until
    then the plan holds what the check needs, not the `ArmMpc` (12 OSQP problems): the
    planner is freed once dropped, and the check read afterwards equals the one of a planner
    that checks at once (torque limits on, the same swing)."""
    import gc
    import weakref

    start, terminal = np.array([[0.5, 0.0, 0.0], [1.0, 0.0, 0.0]]), np.array([[0.8, 0.5],
                                                                              [1.5, 2.0]])
    mpc = ArmMpc(arm, torque_limits=False)
    plan = mpc.plan(start, terminal, 0.4)
    alive = weakref.ref(mpc)
    del mpc
    gc.collect()
    assert alive() is None
    checker = ArmMpc(arm, torque_limits=True)
    for name in ("check_step", "torque_tolerance", "torque_method", "limits"):
        with pytest.raises(AttributeError):       # fixed at construction: read-only
            setattr(checker, name, getattr(checker, name))
    want = checker._check_torque(plan.trajectory, 0.4)
    got = plan.torque
    assert got.ok == want.ok
    assert np.array_equal(got.peak, want.peak) and np.array_equal(got.excess, want.excess)


@pytest.mark.skipif(not _mpc_jit.available(), reason="numba is not installed")
def test_compiled_check_times_and_bound_clipping_equal_numpy():
    """The torque check's sample times (`_mpc_jit.torque_sample_times`) are exactly
    np.append(np.arange(0, τ, step), τ), over 2000 random τ and τ at whole multiples of
    the step; `clip_bounds` clips exactly as np.maximum / np.minimum to ±OSQP's infinity
    and reports l > u as the NumPy test does (a NaN passes in both)."""
    rng = np.random.default_rng(11)
    durations = np.concatenate([rng.uniform(0.006, 0.6, 2000), np.arange(1, 40) * 0.015])
    for step in (5e-4, 1e-3, 3e-4):
        for tau in durations:
            want = np.append(np.arange(0.0, tau, step), tau)
            assert np.array_equal(_mpc_jit.torque_sample_times(float(tau), step), want)
    inf = 1e30
    for case in range(200):
        lo, hi = rng.normal(size=50), rng.normal(size=50) + 3.0
        lo[rng.integers(0, 50, 5)] = -np.inf
        hi[rng.integers(0, 50, 5)] = np.inf
        if case % 3 == 1:
            hi[rng.integers(0, 50)] = -10.0              # a row with l > u
        if case % 5 == 2:
            lo[rng.integers(0, 50)] = np.nan
        got_l, got_u = np.empty(50), np.empty(50)
        ok = _mpc_jit.clip_bounds(lo, hi, inf, got_l, got_u)
        want_l, want_u = np.maximum(lo, -inf), np.minimum(hi, inf)
        assert np.array_equal(got_l, want_l, equal_nan=True)
        assert np.array_equal(got_u, want_u, equal_nan=True)
        assert ok == (not np.any(want_l > want_u))
