"""The planner's compiled flights: the RK4 predictor's own crossing, and the v* secant."""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from wambat.config import GRAVITY, load_object
from wambat.model.flight import simulate_reference
from wambat.planning import flight_kernel
from wambat.planning.flight_kernel import (
    DY_TOL,
    MAX_FLIGHTS,
    SPEED_RANGE,
    crossing_dy,
    target_speeds,
)
from wambat.prediction import task_test

P, D = np.array([0.3, 0.4]), np.array([2.5, 1.03])


def test_crossing_is_the_predictors_task_test_and_near_the_reference_flight():
    """crossing_dy is the final check's number (task_test under "rk4", the planner's grid of
    24 over 1.2 s) to 1e-12 m, and within the predictor's error (10 µm) of DOP853 + brentq."""
    obj = load_object("pingpong")
    rng = np.random.default_rng(42)
    k = 12
    v = np.column_stack([rng.uniform(3, 8, k), rng.uniform(1, 6, k)])
    w = rng.uniform(-150, 150, k)
    got = crossing_dy(P, v, w, obj.e_d, obj.e_m, D, 1.2)
    lib = task_test(P, v, w, obj.e_d, obj.e_m, D, 1.2, predictor="rk4", n_grid=24).dy
    assert np.allclose(got, lib, rtol=0.0, atol=1e-12, equal_nan=True)
    ref = np.full(k, np.nan)
    grid = np.linspace(0.0, 1.2, 1201)
    for i in range(k):
        def x_minus(t, i=i):
            return simulate_reference(P, v[i], w[i], obj.e_d, obj.e_m,
                                      np.array([t]))[0][0, 0] - D[0]
        xs = simulate_reference(P, v[i], w[i], obj.e_d, obj.e_m, grid)[0][:, 0] - D[0]
        change = np.nonzero(np.sign(xs[:-1]) != np.sign(xs[1:]))[0]
        if change.size:            # the first crossing (strong spin can turn a flight back)
            j = change[0]
            t = brentq(x_minus, grid[j], grid[j + 1], xtol=1e-13)
            ref[i] = simulate_reference(P, v[i], w[i], obj.e_d, obj.e_m,
                                        np.array([t]))[0][0, 1] - D[1]
    assert np.array_equal(np.isnan(got), np.isnan(ref)) and np.isfinite(ref).sum() >= 8
    ok = np.isfinite(ref)
    assert np.max(np.abs(got[ok] - ref[ok])) < 1e-5


def _dense_roots(obj, alpha, w, speeds):
    """q_y − d_y over a dense speed grid (S,) for one (α, ω), and its root brackets (finite
    negative then ≥ 0, the task table's rule)."""
    v = np.stack([speeds * np.cos(alpha), speeds * np.sin(alpha)], -1)
    dy = crossing_dy(P, v, np.full(speeds.size, w), obj.e_d, obj.e_m, D, 1.2)
    pairs = np.nonzero(np.isfinite(dy[:-1]) & np.isfinite(dy[1:]) & (dy[:-1] < 0)
                       & (dy[1:] >= 0))[0]
    return [(speeds[j], speeds[j + 1]) for j in pairs]


def test_target_speeds_pass_d_and_agree_with_a_dense_scan():
    """Every v* found passes d (|q_y − d_y| ≤ DY_TOL) and lies in a root bracket of a dense
    400-speed scan; every 'none' has no bracket on that scan; ≤ 5 flights per (α, ω) on
    average (the 10-speed scan and secant step it replaces took ≈ 9-11)."""
    obj = load_object("pingpong")
    sight = np.arctan2(D[1] - P[1], D[0] - P[0])
    alpha = np.linspace(sight + 1e-4, 1.2, 12)
    spin = np.linspace(-60.0, 60.0, 5)
    A, S = np.meshgrid(alpha, spin, indexing="ij")
    speed, flights = target_speeds(P, A.ravel(), S.ravel(), obj.e_d, obj.e_m, D, 1.2,
                                   stride=spin.size)
    found = np.isfinite(speed)
    assert 30 < found.sum() < speed.size
    v = np.stack([speed * np.cos(A.ravel()), speed * np.sin(A.ravel())], -1)[found]
    dy = crossing_dy(P, v, S.ravel()[found], obj.e_d, obj.e_m, D, 1.2)
    assert np.max(np.abs(dy)) <= DY_TOL
    dense = np.geomspace(*SPEED_RANGE, 400)
    for r in range(speed.size):
        brackets = _dense_roots(obj, A.ravel()[r], S.ravel()[r], dense)
        if found[r]:
            assert any(lo - 1e-9 <= speed[r] <= hi + 1e-9 for lo, hi in brackets), r
        else:
            assert not brackets, r
    assert flights.mean() <= 5.0 and flights.max() <= MAX_FLIGHTS


def test_target_speeds_on_threads_pass_d_and_do_not_depend_on_the_thread_count():
    """threads > 1 (a chain of rows per spin): every v* passes d within DY_TOL, the same rows
    have a root as the one-chain reference, their v* agree with it to 1e-4 m/s, and the
    numbers are bit for bit the same on one thread and on two (each chain alone)."""
    import numba

    obj = load_object("pingpong")
    sight = np.arctan2(D[1] - P[1], D[0] - P[0])
    A, S = np.meshgrid(np.linspace(sight + 1e-4, 1.5, 16), np.linspace(-90.0, 75.0, 5),
                       indexing="ij")            # the ball's cold table has rows without roots
    args = (P, A.ravel(), S.ravel(), obj.e_d, obj.e_m, D, 1.2)
    ref, _ = target_speeds(*args, stride=5)
    two, _ = target_speeds(*args, stride=5, threads=2)
    lo, hi = SPEED_RANGE
    one, flights = np.empty(ref.size), np.empty(ref.size, dtype=np.int64)
    prior = numba.get_num_threads()
    numba.set_num_threads(1)            # the same kernel on one thread
    try:
        flight_kernel._solve_chains(P[0], P[1], np.cos(A.ravel()), np.sin(A.ravel()),
                                    S.ravel(), obj.e_d, obj.e_m, GRAVITY, D[0], D[1], 1.2,
                                    flight_kernel._steps(1.2), 1.0 / hi**2, 1.0 / lo**2, 5,
                                    one, flights)
    finally:
        numba.set_num_threads(prior)
    assert np.array_equal(one, two, equal_nan=True)
    found = np.isfinite(ref)
    assert 30 < found.sum() < ref.size and np.array_equal(found, np.isfinite(two))
    assert np.max(np.abs(two[found] - ref[found])) <= 1e-4
    v = np.stack([two * np.cos(A.ravel()), two * np.sin(A.ravel())], -1)[found]
    dy = crossing_dy(P, v, S.ravel()[found], obj.e_d, obj.e_m, D, 1.2)
    assert np.max(np.abs(dy)) <= DY_TOL


def test_target_speeds_without_a_root():
    """None (inf) for d behind the start point and for a steep launch whose flights either
    miss d_x within t_max or pass above d (no root between those: given up after
    NO_CROSSING_HALVINGS halvings of that bracket, well before MAX_FLIGHTS); the
    cold start (stride 1) finds the same roots as the warm one."""
    obj = load_object("pingpong")
    speed, flights = target_speeds(np.array([2.6, 0.4]), np.array([0.5]), np.array([0.0]),
                                   obj.e_d, obj.e_m, D, 1.2)
    assert np.isinf(speed[0]) and flights[0] == 0
    high, used = target_speeds(P, np.array([1.3]), np.array([-400.0]), obj.e_d, obj.e_m,
                            np.array([2.5, -3.0]), 1.2)
    assert np.isinf(high[0]) and used[0] < MAX_FLIGHTS
    alpha = np.repeat(np.linspace(0.4, 1.0, 4), 3)
    spin = np.tile([-30.0, 0.0, 30.0], 4)
    warm, _ = target_speeds(P, alpha, spin, obj.e_d, obj.e_m, D, 1.2, stride=3)
    cold, _ = target_speeds(P, alpha, spin, obj.e_d, obj.e_m, D, 1.2)
    assert np.all(np.isfinite(warm)) and np.allclose(warm, cold, rtol=0.0, atol=1e-4)


def test_predict_one_is_the_rk4_predictor():
    """`predict_one` (the planner's incoming flight) gives the "rk4" predictor's p(t), v(t)
    bit for bit on random states of the three objects and times up to 1.5 s (t = 0 too)."""
    from wambat.config import load_object
    from wambat.prediction import get_predictor

    predictor = get_predictor("rk4")
    rng = np.random.default_rng(11)
    for name in ("pingpong", "dumbbell", "square"):
        o = load_object(name)
        for t in np.concatenate([[0.0, 0.05, 0.1], rng.uniform(0.0, 1.5, 30)]):
            p0, v0 = rng.uniform(-1, 3, 2), rng.uniform(-8, 8, 2)
            w = float(rng.uniform(-60, 60))
            p, v = flight_kernel.predict_one(p0, v0, w, o.e_d, o.e_m, float(t))
            p_ref, v_ref = predictor.predict(p0, v0, w, o.e_d, o.e_m, np.array([t]))
            assert np.array_equal(p, p_ref[0]) and np.array_equal(v, v_ref[0]), (name, t)
