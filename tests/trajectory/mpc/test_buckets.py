"""Horizon buckets of the swing QP (wambat.trajectory.mpc.buckets): the bucket a swing uses,
the knot-time map between layouts, and warm re-plans across bucket changes."""

from __future__ import annotations

import numpy as np
import pytest

from tests.trajectory.mpc.helpers import referee
from wambat.errors import InputError
from wambat.trajectory.mpc.buckets import SwingQPBuckets, bucket_sizes, tail_map
from wambat.trajectory.mpc.generator import ArmMpc, MpcStatus
from wambat.trajectory.mpc.qp import SwingQPSettings, knot_grid

FRAME = 1.0 / 142.0
START = np.array([[0.5, 0.0, 0.0], [1.0, 0.0, 0.0]])
TERMINAL = np.array([[0.8, 0.5], [1.5, 2.0]])



def test_bucket_sizes_and_the_bucket_of_a_swing(arm):
    """Buckets every 25 intervals up to M = 300; a swing of n intervals uses the smallest
    bucket with M_b >= n, one beyond the horizon the largest; bad sizes name the value."""
    assert bucket_sizes(300, 25) == tuple(range(25, 301, 25))
    assert bucket_sizes(60, 25) == (25, 50, 60)
    assert bucket_sizes(300, 300) == (300,)
    with pytest.raises(InputError, match="bucket_knots = 0 must be an integer >= 1"):
        bucket_sizes(300, 0)
    bank = SwingQPBuckets(arm.limits, SwingQPSettings(max_horizon=0.2), bucket_knots=40)
    assert [qp.m for qp in bank.buckets] == [40, 80, 100]
    for tau in np.linspace(0.003, 0.2, 60):
        n, _ = knot_grid(tau, 0.002)
        m = bank.bucket_for(tau).m
        assert m >= n and (m == 40 or m - 40 < n), (tau, n, m)
    assert bank.bucket_for(0.35).m == 100


def test_tail_map_pairs_variables_and_rows_at_the_same_knot_times(arm):
    """Counted back from t*, knot i of a bucket of M_b intervals is knot i + M − M_b of one of
    M: the map pairs states, jerks, dynamics, box and torque rows accordingly (−1 in front of
    the shorter layout)."""
    bank = SwingQPBuckets(arm.limits, SwingQPSettings(max_horizon=0.1), with_torque=True,
                          bucket_knots=20)
    small, big = bank.buckets[0], bank.buckets[-1]
    d = big.m - small.m
    variables, rows, fold = tail_map(big, small)
    assert variables.shape == (small.n_var,) and rows.shape == (small.n_con,)
    j, i, c = 1, 7, 2
    assert variables[small.state_index(j, i, c)] == big.state_index(j, i + d, c)
    assert variables[small.jerk_index(j, i)] == big.jerk_index(j, i + d)
    assert rows[small.rows_box.start + small.state_index(j, i, c)] == (
        big.rows_box.start + big.state_index(j, i + d, c))
    assert rows[(j * small.m + i) * 3 + c] == (j * big.m + i + d) * 3 + c
    assert rows[small.rows_torque.start + 2 * i + 1] == big.rows_torque.start + 2 * (i + d) + 1
    assert np.all(variables >= 0) and np.all(rows >= 0)
    back_vars, back_rows, back_fold = tail_map(small, big)
    assert back_fold[0].size == 0
    assert np.all(back_vars[big.state_index(0, np.arange(d), 0)] == -1)
    assert back_vars[big.state_index(0, d + 3, 1)] == small.state_index(0, 3, 1)
    assert np.sum(back_rows >= 0) == small.n_con


def test_noisy_replans_across_buckets_pass_the_validator(arm):
    """30 re-plans one frame apart from τ = 0.4 s with the terminal state moved by
    σ = (0.01 rad, 0.05 rad/s) every frame cross several buckets (200 → 100 intervals);
    every SOLVED plan passes the dense validator and meets its terminal state to 1e-6; a
    bucket change carries OSQP's adapted ρ and the duals (moved to the new layout) over."""
    rng = np.random.default_rng(42)
    mpc = ArmMpc(arm, torque_limits=False)
    tau = 0.4
    plan = mpc.plan(START, TERMINAL, tau)
    assert plan.status is MpcStatus.SOLVED and mpc.qp.current.m == 200
    traj, age, used, solved = plan.trajectory, 0.0, set(), 0
    for _ in range(30):
        age += FRAME
        tau -= FRAME
        term = TERMINAL + rng.normal(size=(2, 2)) * np.array([0.01, 0.05])
        before = mpc.qp.current
        if len(used) % 2:             # every other bucket: check the take-over itself
            qp = mpc.qp.select(tau)   # what plan does first; then it is a no-op
            if qp is not before:      # warm: OSQP's adapted ρ and the duals carried over
                assert qp.rho() == before._solved_rho != mpc.settings.rho
                _, rows, (first, into) = tail_map(before, qp)
                keep = np.ones(qp.n_con, dtype=bool)
                keep[first] = False
                assert np.array_equal(qp._y_solved[keep], before._y_solved[rows[keep]])
        plan = mpc.plan(np.stack(traj.sample(age), axis=-1), term, tau, elapsed=age)
        qp = mpc.qp.current           # plan selected it (also when select was not called)
        assert qp is mpc.qp.bucket_for(tau)
        n, _ = knot_grid(tau, 0.002)
        assert qp.m >= n > qp.m - 25
        used.add(qp.m)
        if plan.status is MpcStatus.SOLVED:
            solved += 1
            for j in range(2):
                assert max(referee(plan.trajectory, arm.limits[j], j).values()) == 0.0
            end = np.stack(plan.trajectory.sample(tau), axis=-1)[:, :2]
            assert np.max(np.abs(end - term)) < 1e-6
            traj, age = plan.trajectory, 0.0
    assert len(used) >= 4 and solved >= 27


def test_torque_rows_are_kept_across_a_bucket_change(arm):
    """With the torque rows and t* kept, a re-plan that moves to a smaller bucket takes the
    previous linearization's last M_b + 1 knots (views of the same arrays: no RNEA call)."""
    start = np.array([[0.4, 0.0, 0.0], [0.8, 0.0, 0.0]])
    terminal = np.array([[0.6, 1.0], [2.2, 4.0]])
    mpc = ArmMpc(arm)
    tau = 0.452
    assert mpc.plan(start, terminal, tau).status is MpcStatus.SOLVED
    plan = mpc.plan(start, terminal, tau)      # on the first plan: linearized about it
    assert plan.status is MpcStatus.SOLVED and mpc.qp.current.m == 250
    rows = mpc._rows
    assert rows.tau.shape[0] == 251
    traj = plan.trajectory
    frame = 0.004
    plan = mpc.plan(np.stack(traj.sample(frame), axis=-1), terminal, tau - frame)
    assert plan.status is MpcStatus.SOLVED and mpc.qp.current.m == 225
    kept = mpc._rows
    assert kept.tau.shape[0] == 226 and np.shares_memory(kept.d_angle, rows.d_angle)
    assert np.array_equal(kept.d_angle, rows.d_angle[-226:])
    assert plan.torque.excess.max() < 0.0


def test_torque_row_update_writes_the_matrix_values_in_place(arm):
    """Re-linearized torque rows change only their own entries of A's CSC values, and the
    in-place update equals the matrix built from scratch (which `rows()` returns); the
    transposed view used by the warm start follows it."""
    start = np.array([[0.4, 0.0, 0.0], [0.8, 0.0, 0.0]])
    terminal = np.array([[0.6, 1.0], [2.2, 4.0]])
    mpc = ArmMpc(arm, bucket_knots=300)
    mpc.plan(start, terminal, 0.45)
    plan = mpc.plan(start, terminal, 0.45)
    assert plan.status is MpcStatus.SOLVED and mpc._rows is not None
    qp = mpc.qp.current
    built = qp.rows(mpc._rows)[0]
    assert np.array_equal(qp._a_data, built.data)
    assert np.array_equal(qp._a_t.toarray(), built.T.toarray())
    untouched = np.ones(built.nnz, dtype=bool)
    untouched[qp._torque_pos] = False
    assert np.array_equal(qp._a_data[untouched], qp.rows(None)[0].data[untouched])


def test_an_off_plan_bucket_change_starts_from_the_folded_duals(arm):
    """A start 1e-6 rad off the previous plan (so no guess replaces OSQP's iterate): the first
    two bucket changes of a 30-frame sequence take at most 10 OSQP iterations (5 measured)
    because the dropped dynamics rows' duals are folded into the first knot's box rows (25
    without the fold)."""
    mpc = ArmMpc(arm, torque_limits=False)
    plan = mpc.plan(START, TERMINAL, 0.4)
    traj, age, tau, changes = plan.trajectory, 0.0, 0.4, []
    for _ in range(30):
        age += FRAME
        tau -= FRAME
        before = mpc.qp.current
        start = np.stack(traj.sample(age), axis=-1) + 1e-6
        plan = mpc.plan(start, TERMINAL, tau, elapsed=age, start_jerk=traj.jerk(age))
        if mpc.qp.current is not before:
            changes.append(plan.iterations)
        if plan.status is MpcStatus.SOLVED:
            traj, age = plan.trajectory, 0.0
    assert len(changes) >= 3 and max(changes[:2]) <= 10, changes   # 25 without the fold


def test_a_bucket_change_after_a_failed_cycle_starts_from_the_last_solved_iterate(arm):
    """After a solved plan, two infeasible cycles (the second with J2's terminal velocity at
    40 rad/s) leave OSQP's iterate diverged; the next cycle, off the previous plan and in a
    smaller bucket, must start from the last solved iterate (moved along the buckets) and its
    ρ: it finds the same status as a fresh planner, in a few hundred iterations (from the
    diverged iterate it ran to the 4000-iteration limit)."""
    bad = np.array([[0.8, 0.5], [1.5, 40.0]])
    mpc = ArmMpc(arm, torque_limits=False)
    assert mpc.plan(START, TERMINAL, 0.4).status is MpcStatus.SOLVED
    for tau, terminal in ((0.2, TERMINAL), (0.196, bad)):
        failed = mpc.plan(START, terminal, tau)
        assert failed.status is MpcStatus.INFEASIBLE and mpc.qp.current.m == 100
    after = mpc.plan(START + 1e-3, TERMINAL, 0.15)
    assert mpc.qp.current.m == 75
    fresh = ArmMpc(arm, torque_limits=False).plan(START + 1e-3, TERMINAL, 0.15)
    assert after.status is fresh.status is MpcStatus.INFEASIBLE
    assert after.iterations <= 400, after.iterations
