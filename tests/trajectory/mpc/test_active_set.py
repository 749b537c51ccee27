"""The structured active-set solve of the swing QP (`wambat.trajectory.mpc.active_set`), the
exact warm start built from it, and the one-sided pinned rows (`_mpc_jit.open_pins`)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tests.trajectory.mpc.helpers import referee
from wambat.trajectory.mpc import active_set as _mpc_active
from wambat.trajectory.mpc import kernels as _mpc_jit
from wambat.trajectory.mpc.generator import ArmMpc, MpcStatus
from wambat.trajectory.mpc.qp import QPStatus, SwingQP, SwingQPSettings

FRAME = 1.0 / 142.0       # [s] the camera period of the benchmark



def _ranges(term):
    return np.repeat(term[:, :1], 2, 1), np.repeat(term[:, 1:], 2, 1)


def _random_problem(rng, limits, tau):
    """A start inside the limits and a terminal state that asks for a swing with
    accelerations of 3-12 % of Ψ τ² beyond the mean velocity's (bounds often active)."""
    start, term = np.zeros((2, 3)), np.zeros((2, 2))
    for j, lim in enumerate(limits):
        width = lim.angle[1] - lim.angle[0]
        start[j] = [lim.angle[0] + rng.uniform(0.3, 0.7) * width,
                    rng.uniform(-0.5, 0.5) * lim.velocity[1],
                    rng.uniform(-0.3, 0.3) * lim.acceleration[1]]
        term[j, 1] = rng.uniform(-0.9, 0.9) * lim.velocity[1]
        term[j, 0] = (start[j, 0] + (start[j, 1] + term[j, 1]) / 2 * tau
                      + rng.choice([-1, 1]) * rng.uniform(0.03, 0.12) * lim.acceleration[1]
                      * tau**2)
    return start, term


def _kkt_errors(qp, z, y):
    """(stationarity, primal infeasibility, complementarity) of (z, y) for the QP's rows as
    last set (scaled units): max |P z + Aᵀ y|, max excess of A z over [l, u], max distance
    of A z from the bound that a dual of |y| > 1e-9 presses on (inequality rows)."""
    a, lo, hi = qp.rows()
    az = a @ z
    stationarity = float(np.max(np.abs(qp.solver_cost() @ z + a.T @ y)))
    infeasible = float(max(np.max(lo - az), np.max(az - hi)))
    ineq = hi - lo > 1e-12
    comp = float(max(np.max(np.where((y > 1e-9) & ineq, hi - az, 0.0)),
                     np.max(np.where((y < -1e-9) & ineq, az - lo, 0.0))))
    return stationarity, infeasible, comp


def test_exact_start_meets_the_qp_kkt_conditions(arm):
    """On 60 seeded random swings (0.15-0.3 s, both joints, WAM limits), whenever the
    structured solve reports EXACT its (z, y) satisfy the KKT conditions of the whole
    SwingQP as built for OSQP (stationarity, every row's bounds, complementarity; to 1e-8),
    so it is the QP's optimum; this holds from the last solution's working set and from an
    empty one. The cases cover active acceleration bounds, active jerk bounds and both
    together, and at least 30 of them are EXACT."""
    rng = np.random.default_rng(7)
    qp = SwingQP(arm.limits, SwingQPSettings(max_horizon=0.3))
    box = qp.rows_box.start
    exact = acc_active = jerk_active = both = 0
    for _ in range(60):
        tau = rng.uniform(0.15, 0.3)
        start, term = _random_problem(rng, arm.limits, tau)
        qp.reset()
        if qp.solve(start, *_ranges(term), tau).status is not QPStatus.SOLVED:
            continue
        s, _, pinned = qp._last_solve
        warm_duals = qp._y_solved.copy()
        for duals in (warm_duals, np.zeros_like(warm_duals)):
            qp._y_solved = duals
            z, y = qp._exact_start(s, pinned, np.zeros(2), term, *_ranges(term), None)
            if z is None:
                continue
            exact += 1
            errors = _kkt_errors(qp, z, y)
            assert max(errors) < 1e-8, errors
            knots = np.arange(s + 1, qp.m + 1)
            acc = box + qp.state_index(np.arange(2)[:, None], knots[None, :], 2)
            jerk = box + qp.jerk_index(np.arange(2)[:, None], np.arange(s, qp.m)[None, :])
            a_on, j_on = np.any(np.abs(y[acc]) > 1e-9), np.any(np.abs(y[jerk]) > 1e-9)
            acc_active += a_on
            jerk_active += j_on
            both += a_on and j_on
    assert exact >= 30
    assert acc_active >= 3 and jerk_active >= 10 and both >= 1, (acc_active, jerk_active, both)


def test_exact_start_equals_osqp_run_to_tight_tolerance(arm):
    """The structured optimum equals OSQP's own solution of the same QP run to eps = 1e-9
    (states at every knot within 1e-6 of each component's range) on 3 seeded swings of 0.2 s
    whose solutions hold acceleration or jerk bounds."""
    rng = np.random.default_rng(3)
    qp = SwingQP(arm.limits, SwingQPSettings(max_horizon=0.2))
    checked = 0
    while checked < 3:
        start, term = _random_problem(rng, arm.limits, 0.2)
        qp.reset()
        if qp.solve(start, *_ranges(term), 0.2).status is not QPStatus.SOLVED:
            continue
        s, _, pinned = qp._last_solve
        qp._y_solved = np.zeros(qp.n_con)
        z, _ = qp._exact_start(s, pinned, np.zeros(2), term, *_ranges(term), None)
        if z is None:
            continue
        qp.solver.update_settings(eps_abs=1e-9, eps_rel=1e-9, max_iter=200000)
        tight = qp.solver.solve(raise_error=False)
        qp.solver.update_settings(eps_abs=qp.settings.eps, eps_rel=qp.settings.eps,
                                  max_iter=qp.settings.max_iter)
        assert tight.info.status_val == 1       # OSQP_SOLVED
        diff = np.abs(qp.unpack(z) - qp.unpack(np.array(tight.x)))[:, s + 1:]
        width = qp._comp_lim[:, None, :3]
        assert np.max(diff / width) < 1e-6
        checked += 1


def test_state_box_beyond_the_solve_is_reported_and_osqp_solves_from_the_step(arm):
    """A swing whose optimum without the θ̇ box would exceed J1's velocity range (mean
    velocity 1.56 rad/s between end velocities of 1.5, range 1.6) is reported STATE_BOX,
    not EXACT; the warm solve then falls back to the step of `_mpc_warm` and OSQP still
    solves it, inside the θ̇ box to eps."""
    qp = SwingQP(arm.limits, SwingQPSettings(max_horizon=0.3))
    tau = 0.3
    start = np.array([[0.5, 1.5, 0.0], [1.0, 0.0, 0.0]])
    term = np.array([[0.5 + 1.56 * tau, 1.5], [1.2, 1.0]])
    res = qp.solve(start, *_ranges(term), tau)
    assert res.status is QPStatus.SOLVED
    s, _, pinned = qp._last_solve
    assert qp._exact_start(s, pinned, np.zeros(2), term, *_ranges(term), None) == (None, None)
    assert qp.last_exact == _mpc_active.STATE_BOX
    again = qp.solve(start, *_ranges(term), tau, guess=qp.unpack(qp._last_iterate[0]))
    assert qp.last_exact == _mpc_active.STATE_BOX
    assert again.status is QPStatus.SOLVED
    assert np.max(again.knots[0, :, 1]) < arm.limits[0].velocity[1]


def test_terminal_ranges_are_not_solved_exactly(arm):
    """With a range rather than an equality at t* the structured solve is not used
    (NOT_EQUALITY) and the warm solve falls back to the step."""
    qp = SwingQP(arm.limits, SwingQPSettings(max_horizon=0.2))
    start = np.array([[0.5, 0.0, 0.0], [1.0, 0.0, 0.0]])
    angle = np.array([[0.55, 0.6], [1.1, 1.2]])
    velocity = np.array([[0.2, 0.4], [0.5, 1.0]])
    first = qp.solve(start, angle, velocity, 0.2)
    assert first.status is QPStatus.SOLVED
    again = qp.solve(start, angle, velocity, 0.2, guess=qp.unpack(qp._last_iterate[0]))
    assert qp.last_exact == _mpc_active.NOT_EQUALITY
    assert again.status is QPStatus.SOLVED


def test_warm_replans_start_at_the_optimum_and_pass_the_referee(arm):
    """30 warm re-plans one camera frame apart with the terminal state moved by σ = (0.01
    rad, 0.05 rad/s) each frame (the benchmark's noisy case): every solved cycle started at
    the exact optimum takes one OSQP iteration, at least 25 cycles do, and every solved plan
    meets the terminal state to 1e-6 and passes the dense validator (20 kHz) within 1e-9."""
    mpc = ArmMpc(arm, torque_limits=False)
    start = np.array([[0.5, 0.0, 0.0], [1.0, 0.0, 0.0]])
    terminal = np.array([[0.8, 0.5], [1.5, 2.0]])
    tau = 0.4
    plan = mpc.plan(start, terminal, tau)
    traj, age = plan.trajectory, 0.0
    rng = np.random.default_rng(42)
    exact = 0
    for _ in range(30):
        age += FRAME
        tau -= FRAME
        start = np.stack(traj.sample(age), axis=-1)
        term = terminal + rng.normal(size=(2, 2)) * np.array([0.01, 0.05])
        plan = mpc.plan(start, term, tau, elapsed=age)
        if plan.status is not MpcStatus.SOLVED:
            continue
        if mpc.qp.current.last_exact == _mpc_active.EXACT:
            exact += 1
            assert plan.iterations == 1
        end = np.stack(plan.trajectory.sample(tau), axis=-1)[:, :2]
        assert np.max(np.abs(end - term)) < 1e-6
        for j in range(2):
            assert max(referee(plan.trajectory, arm.limits[j], joint=j).values()) < 1e-9
        traj, age = plan.trajectory, 0.0
    assert exact >= 25


def test_binding_torque_rows_fall_back_and_still_hold(arm):
    """With J2's torque limit at 80 % of the free swing's peak, the structured solve (which
    leaves the torque rows out) is rejected by `torque_rows_hold` in the cycles where it
    would break a torque row (TORQUE_ROWS), and the re-plans still end SOLVED."""
    start = np.array([[0.4, 0.0, 0.0], [0.8, 0.0, 0.0]])
    terminal = np.array([[0.6, 1.0], [2.2, 4.0]])
    free = ArmMpc(arm, torque_limits=False).plan(start, terminal, 0.45)
    tight = 0.8 * free.torque.peak[1]
    limits = (arm.limits[0], dataclasses.replace(arm.limits[1], torque=(-tight, tight)))
    mpc = ArmMpc(arm, limits=limits, torque_limits=True)
    plan = mpc.plan(start, terminal, 0.45)
    assert plan.status is MpcStatus.SOLVED
    traj, age, tau = plan.trajectory, 0.0, 0.45
    codes = []
    for _ in range(10):
        age += FRAME
        tau -= FRAME
        plan = mpc.plan(np.stack(traj.sample(age), axis=-1), terminal, tau, elapsed=age)
        codes.append(mpc.qp.current.last_exact)
        assert plan.status is MpcStatus.SOLVED
        assert np.all(np.abs(plan.torque.peak[1]) <= tight + mpc.torque_tolerance)
        traj, age = plan.trajectory, 0.0
    assert _mpc_active.TORQUE_ROWS in codes


def test_torque_rows_hold_agrees_with_the_constraint_matrix(arm):
    """`torque_rows_hold` decides as the QP's own torque rows do (A z within [l, u] on the
    rows after knot s), on 40 random variable vectors around a solved swing, both ways."""
    mpc = ArmMpc(arm, torque_limits=True)
    start = np.array([[0.4, 0.0, 0.0], [0.8, 0.0, 0.0]])
    terminal = np.array([[0.6, 1.0], [2.2, 4.0]])
    traj = mpc.plan(start, terminal, 0.45).trajectory
    plan = mpc.plan(np.stack(traj.sample(FRAME), axis=-1), terminal, 0.45 - FRAME,
                    elapsed=FRAME)       # on the previous plan: linearized torque rows
    assert plan.status is MpcStatus.SOLVED and mpc._rows is not None
    qp, rows = mpc.qp.current, mpc._rows
    a, _, _ = qp.rows(rows)
    s = qp._last_solve[0]
    x0 = qp._last_iterate[0]
    n1 = qp.m + 1
    t0 = (a @ x0)[qp.rows_torque].reshape(n1, 2)
    rng = np.random.default_rng(5)
    seen = set()
    for _ in range(40):
        z = x0 * (1 + 1e-3 * rng.normal(size=x0.size))
        margin = rng.choice([10.0, 1e-3])         # [N m] around the rows at x0
        lo, hi = t0 - margin * rng.uniform(0.5, 1, t0.shape), t0 + margin
        tq = (a @ z)[qp.rows_torque].reshape(n1, 2)
        want = bool(np.all((lo[s + 1:] <= tq[s + 1:]) & (tq[s + 1:] <= hi[s + 1:])))
        got = _mpc_active.torque_rows_hold(z, qp._var_scale, s, qp.m, rows.d_angle,
                                           rows.d_velocity, rows.d_acceleration, lo, hi)
        assert got == want
        seen.add(want)
    assert seen == {True, False}


@pytest.mark.skipif(not _mpc_jit.available(), reason="numba is not installed")
def test_compiled_open_pins_equals_the_numpy_reference(arm):
    """`_mpc_jit.open_pins` widens exactly the pinned rows (knots 0..s, jerks before s) as
    `SwingQP._open_pins` does, each on the side its dual does not press on; no other row
    changes."""
    qp = SwingQP(arm.limits, SwingQPSettings(max_horizon=0.1))
    rng = np.random.default_rng(1)
    for s in (0, 1, 7, qp.m - 3):
        lo, hi = rng.normal(size=qp.n_var), rng.normal(size=qp.n_var)
        y = rng.normal(size=qp.n_var)
        ref_l, ref_u, got_l, got_u = lo.copy(), hi.copy(), lo.copy(), hi.copy()
        qp._open_pins(ref_l, ref_u, y, s)
        _mpc_jit.open_pins(got_l, got_u, y, s, qp.k, qp.m, qp.pin_band)
        assert np.array_equal(ref_l, got_l) and np.array_equal(ref_u, got_u)
        changed = (ref_l != lo) | (ref_u != hi)
        assert changed.sum() == qp.k * ((s + 1) * 3 + s)
        assert np.all(ref_l[y > 0] <= lo[y > 0]) and np.all(ref_u[y <= 0] >= hi[y <= 0])


def test_rows_give_the_pins_as_posed_after_an_exact_start(arm):
    """After a warm solve that started at the exact optimum, OSQP holds the pinned rows
    opened one-sided (by `PIN_BAND`, each on its dual's free side), while `SwingQP.rows`
    (the problem for an independent LP) still gives them as equalities, and OSQP's solution
    keeps the pinned state at knot s to within eps of each range."""
    qp = SwingQP(arm.limits, SwingQPSettings(max_horizon=0.2))
    start = np.array([[0.5, 0.0, 0.0], [1.0, 0.0, 0.0]])
    term = np.array([[0.53, 0.3], [1.1, 1.0]])
    assert qp.solve(start, *_ranges(term), 0.19).status is QPStatus.SOLVED
    res = qp.solve(start, *_ranges(term), 0.19, guess=qp.unpack(qp._last_iterate[0]))
    assert qp.last_exact == _mpc_active.EXACT and res.iterations == 1
    s = qp._last_solve[0]
    pins = qp.rows_box.start + np.concatenate([qp._x_idx[:, : (s + 1) * 3].ravel(),
                                               qp._u_idx[:, :s].ravel()])
    _, lo, hi = qp.rows()
    assert np.array_equal(lo[pins], hi[pins])
    assert np.all(qp._u[pins] - qp._l[pins] == 2 * qp.pin_band)
    osqp_knot_s = qp.unpack(np.array(qp.solver._solver.solution.x))[:, s]
    assert np.max(np.abs(osqp_knot_s - qp._last_solve[2][:, s]) / qp._comp_lim[:, :3]) < 1e-3


def test_swings_at_the_edge_of_the_reachable_set_settle_from_an_empty_working_set(arm):
    """Swings of 80 and 120 intervals from θ̈ = 0 whose φ lies within 10⁻⁷..10⁻³ Ψ τ² of the
    most that J1 can reach (found by an independent LP, scipy's HiGHS): held max-jerk runs
    between the pinned knot and an acceleration plateau, where J1's tightened bounds make
    the run exactly 40 intervals long (a degenerate set of multipliers that made the
    active-set method cycle). From an empty working set none ends NOT_CONVERGED, at least
    20 of the 40 are EXACT, and every EXACT one meets the QP's KKT conditions to 1e-8."""
    from scipy.optimize import linprog

    rng = np.random.default_rng(1)
    lim = arm.limits[0]
    h = 0.002
    outcomes = []
    for n in (80, 120):
        qp = SwingQP([lim], SwingQPSettings(max_horizon=n * h, max_iter=1))
        lo, hi = qp._box["lo"][0], qp._box["hi"][0]
        w0, w1 = _mpc_active._terminal_weights(n, h)
        diff = np.eye(n) - np.eye(n, k=-1)
        for _ in range(20):
            om0, omega, sign = rng.uniform(-0.8, 0.8), rng.uniform(-1.2, 1.2), rng.choice([-1, 1])
            lp = linprog(-sign * w0[1:], A_ub=np.vstack([diff, -diff]),
                         b_ub=np.concatenate([np.full(n, hi[3] * h), np.full(n, -lo[3] * h)]),
                         A_eq=w1[1:][None], b_eq=[omega - om0], bounds=[(lo[2], hi[2])] * n,
                         method="highs")
            if lp.status != 0:
                continue
            inside = 10 ** rng.uniform(-7, -3) * (hi[2] - lo[2]) * (n * h) ** 2 / 16
            phi = 1.5 + n * h * om0 - sign * lp.fun - sign * inside     # just reachable
            start, term = np.array([[1.5, om0, 0.0]]), np.array([[phi, omega]])
            qp.reset()
            qp.solve(start, *_ranges(term), n * h)    # sets the bounds (one iteration)
            s, _, pinned = qp._last_solve
            qp._y_solved = np.zeros(qp.n_con)
            z, y = qp._exact_start(s, pinned, np.zeros(1), term, *_ranges(term), None)
            outcomes.append(qp.last_exact)
            if z is not None:
                assert max(_kkt_errors(qp, z, y)) < 1e-8
    assert _mpc_active.NOT_CONVERGED not in outcomes
    assert outcomes.count(_mpc_active.EXACT) >= 20, outcomes
