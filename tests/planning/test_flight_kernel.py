"""The compiled RK4 task test against the reference integrator and the library's RK4."""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from wambat.config import load_object
from wambat.model.flight import simulate_reference
from wambat.planning.flight_kernel import STEP, _kernel, crossing_dy, scan_dy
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


def test_scan_stops_at_the_first_root_bracket_with_the_full_grids_numbers():
    obj = load_object("pingpong")
    p, d = np.array([0.3, 0.4]), np.array([2.5, 1.03])
    alpha = np.linspace(0.3, 1.2, 7)
    w = np.linspace(-60.0, 60.0, 7)
    speeds = np.geomspace(1.5, 20.0, 10)
    got = scan_dy(p, alpha, w, speeds, obj.e_d, obj.e_m, d, 1.2)
    A, V = np.meshgrid(alpha, speeds, indexing="ij")
    full = crossing_dy(p, np.stack([V * np.cos(A), V * np.sin(A)], -1).reshape(-1, 2),
                       np.repeat(w, speeds.size), obj.e_d, obj.e_m, d, 1.2).reshape(A.shape)
    stopped = 0
    for r in range(alpha.size):
        pair = np.nonzero((full[r, :-1] < 0) & (full[r, 1:] >= 0))[0]
        last = pair[0] + 1 if pair.size else speeds.size - 1
        assert np.array_equal(got[r, :last + 1], full[r, :last + 1], equal_nan=True)
        assert np.all(np.isnan(got[r, last + 1:]))
        stopped += last + 1 < speeds.size
    assert stopped >= 3                  # the scan did stop early on several rows


def test_out_of_reach_pruning_changes_no_result():
    """The early stop (d_x provably out of reach) against integrating every flight to t_max:
    bitwise the same, over slow, fast, spinning, rising and falling flights."""
    obj = load_object("pingpong")
    rng = np.random.default_rng(7)
    K = 3000
    speed = rng.uniform(0.5, 20.0, K)
    angle = rng.uniform(-1.2, 1.5, K)
    w = rng.uniform(-400.0, 400.0, K)
    vx, vy = speed * np.cos(angle), speed * np.sin(angle)
    args = (0.3, 0.4, vx, vy, w, obj.e_d, obj.e_m, 9.81, 2.5, 1.03, STEP, 1.2)
    pruned, full = np.empty(K), np.empty(K)
    _kernel(*args, pruned, True)
    _kernel(*args, full, False)
    assert np.array_equal(pruned, full, equal_nan=True)
    assert 0.2 < np.isnan(full).mean() < 0.9          # both kinds of flight are present
