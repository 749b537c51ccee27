"""The compiled RK4 task test against the reference integrator and the library's RK4."""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from wambat.config import load_object
from wambat.model.flight import simulate_reference
from wambat.planning.flight_kernel import crossing_dy
from wambat.prediction import task_test


def test_crossing_matches_the_reference_flight_and_the_rk4_predictor():
    obj = load_object("pingpong")
    rng = np.random.default_rng(42)
    K = 12
    v = np.column_stack([rng.uniform(3, 8, K), rng.uniform(1, 6, K)])
    w = rng.uniform(-150, 150, K)
    p, d = np.array([0.3, 0.4]), np.array([2.5, 1.03])
    got = crossing_dy(p, v, w, obj.e_d, obj.e_m, d, 1.2)
    ref = np.full(K, np.nan)
    grid = np.linspace(0.0, 1.2, 1201)
    for i in range(K):
        def x_minus(t, i=i):
            return simulate_reference(p, v[i], w[i], obj.e_d, obj.e_m,
                                      np.array([t]))[0][0, 0] - d[0]
        xs = simulate_reference(p, v[i], w[i], obj.e_d, obj.e_m, grid)[0][:, 0] - d[0]
        change = np.nonzero(np.sign(xs[:-1]) != np.sign(xs[1:]))[0]
        if change.size:            # the first crossing (strong spin can turn a flight back)
            k = change[0]
            t = brentq(x_minus, grid[k], grid[k + 1], xtol=1e-13)
            ref[i] = simulate_reference(p, v[i], w[i], obj.e_d, obj.e_m,
                                        np.array([t]))[0][0, 1] - d[1]
    assert np.array_equal(np.isnan(got), np.isnan(ref)) and np.isfinite(ref).sum() >= 8
    ok = np.isfinite(ref)
    assert np.max(np.abs(got[ok] - ref[ok])) < 1e-7
    lib = task_test(p, v, w, obj.e_d, obj.e_m, d, 1.2, predictor="rk4", n_grid=200).dy
    assert np.max(np.abs(lib[ok] - ref[ok])) < 1e-5
