"""The swing QP's second OSQP problem without the torque rows (`SwingQP._free`): used when
the exact warm start's optimum meets the torque rows, and the torque rows' matrix values
handed to OSQP only when the problem with them is solved."""

from __future__ import annotations

import dataclasses

import numpy as np
import osqp

from wambat.trajectory.mpc import active_set as _mpc_active
from wambat.trajectory.mpc.generator import ArmMpc, MpcStatus
from wambat.trajectory.mpc.qp import QPStatus, TorqueRows

FRAME = 1.0 / 142.0       # [s] the camera period of the benchmark
START = np.array([[0.4, 0.0, 0.0], [0.8, 0.0, 0.0]])
TERMINAL = np.array([[0.6, 1.0], [2.2, 4.0]])



def _tight_solve(qp, torque):
    """OSQP's result for the whole QP with torque rows `torque` and the bounds of the last
    solve (`SwingQP.rows`, pins as posed), by a fresh OSQP to eps = 1e-9."""
    a, lo, hi = qp.rows(torque)
    ref = osqp.OSQP()
    ref.setup(qp.solver_cost(), np.zeros(qp.n_var), a, np.maximum(lo, -1e30),
              np.minimum(hi, 1e30), verbose=False, polishing=False, eps_abs=1e-9,
              eps_rel=1e-9, max_iter=400000)
    return ref.solve(raise_error=False)


def _tight_solution(qp, torque):
    """The independent reference: `_tight_solve`'s solution (asserted solved)."""
    res = _tight_solve(qp, torque)
    assert res.info.status_val == osqp.SolverStatus.OSQP_SOLVED
    return np.array(res.x)


def _range_error(qp, z, ref, s):
    """Largest difference of the states after knot s, in units of each component's range."""
    diff = np.abs(qp.unpack(z) - qp.unpack(ref))[:, s + 1:]
    return float(np.max(diff / qp._comp_lim[:, None, :3]))


def test_exact_cycles_solve_without_the_torque_rows_at_the_whole_qps_optimum(arm):
    """In 20 warm re-plans with the WAM's torque limits (the benchmark's torque case, noisy
    terminal), every cycle started at the exact optimum runs OSQP on the problem without
    torque rows, in one iteration; the optimum OSQP was started at is the optimum of the
    whole QP with its torque rows (a fresh OSQP run to eps = 1e-9: within 1e-6 of each
    range), OSQP's answer is within its eps of it, and every plan ends SOLVED."""
    mpc = ArmMpc(arm, torque_limits=True)
    plan = mpc.plan(START, TERMINAL, 0.45)
    assert plan.status is MpcStatus.SOLVED
    traj, age, tau = plan.trajectory, 0.0, 0.45
    rng = np.random.default_rng(42)
    starts = []
    for qp in mpc.qp.buckets:        # record where each free problem is started
        def record(z, y, _qp=qp, _warm=qp._free.warm_start):
            starts.append(z.copy())
            _warm(z, y)
        qp._free.warm_start = record
    free = 0
    for _ in range(20):
        age += FRAME
        tau -= FRAME
        term = TERMINAL + rng.normal(size=(2, 2)) * np.array([0.01, 0.05])
        starts.clear()
        plan = mpc.plan(np.stack(traj.sample(age), axis=-1), term, tau, elapsed=age)
        assert plan.status is MpcStatus.SOLVED
        qp = mpc.qp.current
        if qp.last_exact != _mpc_active.EXACT:
            assert not qp.last_free
            traj, age = plan.trajectory, 0.0
            continue
        assert qp.last_free and plan.iterations == 1 and len(starts) == 1
        free += 1
        ref = _tight_solution(qp, mpc._rows)
        s = qp._last_solve[0]
        assert _range_error(qp, starts[0], ref, s) < 1e-6
        assert _range_error(qp, qp._last_iterate[0], ref, s) < 2 * qp.settings.eps
        traj, age = plan.trajectory, 0.0
    assert free >= 15


def test_torque_row_values_reach_osqp_before_the_problem_with_them_is_solved(arm):
    """Rows R1 with zero coefficients are given to OSQP by a solve with torque rows; a warm
    solve with new rows R2 (wide margins, so they hold at the exact optimum) runs the
    problem without them and leaves OSQP's matrix behind; the next solve with R2 and a
    tight margin on J2 (binding) runs the problem with torque rows, which must get R2's
    values first: its solution is the whole QP's with R2 (a fresh OSQP to eps = 1e-9: within
    5 eps of each range; the binding rows move the optimum by more than 30 eps), and with
    R1's matrix those bounds have no solution at all (a fresh OSQP: primal infeasible)."""
    mpc = ArmMpc(arm, torque_limits=True)
    plan = mpc.plan(START, TERMINAL, 0.45)
    qp = mpc.qp.current
    angle, velocity = np.repeat(TERMINAL.T[:, :, None], 2, axis=2)
    ref = mpc._reference(qp, plan.trajectory, 0.45, 0.0)
    zero = np.zeros((qp.m + 1, 2, 2))
    r1 = TorqueRows(np.zeros((qp.m + 1, 2)), zero, zero, zero, ref, np.zeros(2))
    wide = mpc._linearize(ref, np.array([-100.0, -100.0]))
    peak = float(np.max(np.abs(wide.tau[:, 1])))
    hi = mpc.limits[1].torque[1]
    tight = dataclasses.replace(wide, margin=np.array([0.0, hi - 0.85 * peak]))

    assert qp.solve(START, angle, velocity, 0.45, torque=r1).status is QPStatus.SOLVED
    assert not qp.last_free
    res = qp.solve(START, angle, velocity, 0.45, torque=wide,
                   guess=qp.unpack(qp._last_iterate[0]))
    assert res.status is QPStatus.SOLVED
    assert qp.last_exact == _mpc_active.EXACT and qp.last_free and qp._matrix_stale
    unbound = qp._last_iterate[0]
    res = qp.solve(START, angle, velocity, 0.45, torque=tight)
    assert res.status is QPStatus.SOLVED and not qp.last_free and not qp._matrix_stale
    s = qp._last_solve[0]
    got = qp._last_iterate[0]
    ref = _tight_solution(qp, tight)
    assert _range_error(qp, got, ref, s) < 5 * qp.settings.eps
    assert _range_error(qp, unbound, ref, s) > 30 * qp.settings.eps   # the rows bind
    # R1's matrix with these bounds has no solution: OSQP left with it would not solve
    assert _tight_solve(qp, r1).info.status_val == osqp.SolverStatus.OSQP_PRIMAL_INFEASIBLE


def test_refine_continues_the_problem_that_solved_last(arm):
    """After a cycle solved without the torque rows, `refine` runs that same problem with
    eps / 10 (its iterate stays at the optimum: one more iteration at most 5, SOLVED), and
    the problem with torque rows keeps its own eps."""
    mpc = ArmMpc(arm, torque_limits=True)
    traj = mpc.plan(START, TERMINAL, 0.45).trajectory
    plan = mpc.plan(np.stack(traj.sample(FRAME), axis=-1), TERMINAL, 0.45 - FRAME,
                    elapsed=FRAME)
    qp = mpc.qp.current
    assert plan.status is MpcStatus.SOLVED and qp.last_free
    more = qp.refine()
    assert more.status is QPStatus.SOLVED and qp.last_free
    assert qp._free.solver.settings.eps_abs == qp.settings.eps
    assert qp._osqp.solver.settings.eps_abs == qp.settings.eps


def test_step_size_taken_over_reaches_osqp_when_it_iterates_and_follows_failed_solves(arm):
    """ρ across buckets (`take_over` leaves it pending): 50 noisy re-plans without torque
    rows (seed 0: some cycles fail after many iterations, and OSQP adapts ρ in them). After
    every solved cycle the ρ a bucket change would hand over is OSQP's own (or the one
    pending), also after a failed solve followed by one-iteration cycles; a cycle that
    iterates from a pending ρ gives it to OSQP first, and an exact start (one iteration)
    does not refactorize for it."""
    mpc = ArmMpc(arm, torque_limits=False)
    start, terminal = np.array([[0.5, 0.0, 0.0], [1.0, 0.0, 0.0]]), np.array([[0.8, 0.5],
                                                                              [1.5, 2.0]])
    plan = mpc.plan(start, terminal, 0.4)
    set_to = []
    for qp in mpc.qp.buckets:
        def record(rho, _qp=qp, _set=qp._osqp.set_rho):
            set_to.append((_qp, rho))
            _set(rho)
        qp._osqp.set_rho = record
    rng = np.random.default_rng(0)
    traj, age, tau = plan.trajectory, 0.0, 0.4
    failed_then_solved = handed = 0
    failed = False
    for _ in range(50):
        age += FRAME
        tau -= FRAME
        term = terminal + rng.normal(size=(2, 2)) * np.array([0.01, 0.05])
        before = mpc.qp.current
        pending = mpc.qp.bucket_for(tau)
        set_to.clear()
        plan = mpc.plan(np.stack(traj.sample(age), axis=-1), term, tau, elapsed=age)
        qp = mpc.qp.current
        if qp is not before and set_to:        # a change of bucket handed ρ to OSQP
            assert qp is pending and set_to[0][0] is qp
            assert qp.last_exact != _mpc_active.EXACT
            handed += 1
        if qp.last_exact == _mpc_active.EXACT and plan.iterations == 1:
            assert not set_to
        if plan.status is not MpcStatus.SOLVED:
            failed = True
            continue
        expected = qp._rho_pending if qp._rho_pending is not None else qp._osqp.rho()
        assert qp._solved_rho == expected
        failed_then_solved += failed
        failed = False
        traj, age = plan.trajectory, 0.0
    assert failed_then_solved >= 1
