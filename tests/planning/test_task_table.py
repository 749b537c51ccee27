"""The task table of (53): v*(α, ω) by the compiled secant, and its sign tests."""

from __future__ import annotations

import numpy as np

from wambat.config import load_object
from wambat.planning.flight_kernel import DY_TOL, crossing_dy
from wambat.planning.task_table import build_task_table
from wambat.prediction import task_test

P, D = np.array([0.3, 0.4]), np.array([2.5, 1.03])


def test_rk4_table_entries_pass_d():
    """Every finite v* of the "rk4" table sends its (α, ω) flight through d (|q_y − d_y| ≤
    DY_TOL under the predictor's own task test); the table has entries with and without."""
    for name in ("pingpong", "dumbbell", "square"):
        o = load_object(name)
        table = build_task_table(P, o.e_d, o.e_m, D, "rk4", 1.2, 24, (-60.0, 60.0), 1.2)
        A, S = np.meshgrid(table.alpha, table.spin, indexing="ij")
        ok = np.isfinite(table.speed)
        assert 0.5 * ok.size < ok.sum() < ok.size
        sp = table.speed[ok]
        v = np.stack([sp * np.cos(A[ok]), sp * np.sin(A[ok])], -1)
        dy = task_test(P, v, S[ok], o.e_d, o.e_m, D, 1.2, predictor="rk4", n_grid=24).dy
        assert np.max(np.abs(dy)) <= DY_TOL * 1.0001


def test_residual_sign_is_the_flights_sign():
    """Away from the root (|‖v‖ − v*| > 0.1 m/s) the table's residual has the sign of
    q_y − d_y of the flight itself, over random launches inside the table's range."""
    o = load_object("pingpong")
    table = build_task_table(P, o.e_d, o.e_m, D, "rk4", 1.2, 24, (-40.0, 40.0), 1.1)
    rng = np.random.default_rng(3)
    k = 600
    alpha = rng.uniform(table.sight + 0.05, 1.05, k)
    speed = rng.uniform(4.0, 12.0, k)
    w = rng.uniform(-40.0, 40.0, k)
    v = np.stack([speed * np.cos(alpha), speed * np.sin(alpha)], -1)
    g = table.residual(v, w)
    dy = crossing_dy(P, v, w, o.e_d, o.e_m, D, 1.2)
    use = np.isfinite(g) & np.isfinite(dy) & (np.abs(g) > 0.1)
    assert use.sum() > 300
    assert np.array_equal(np.sign(g[use]), np.sign(dy[use]))


def test_closed_form_table_keeps_the_scan_path():
    """The other predictors keep the 10-speed scan and secant step through their own task
    test: their v* pass d within 2 mm under that predictor."""
    o = load_object("pingpong")
    table = build_task_table(P, o.e_d, o.e_m, D, "closed_form", 1.2, 24, (-30.0, 30.0), 1.0)
    A, S = np.meshgrid(table.alpha, table.spin, indexing="ij")
    ok = np.isfinite(table.speed)
    assert ok.sum() > 0.5 * ok.size
    sp = table.speed[ok]
    v = np.stack([sp * np.cos(A[ok]), sp * np.sin(A[ok])], -1)
    dy = task_test(P, v, S[ok], o.e_d, o.e_m, D, 1.2, predictor="closed_form", n_grid=24).dy
    assert np.max(np.abs(dy)) < 2e-3


def test_table_on_threads_is_the_same_grid_and_passes_d():
    """table_threads > 1: the same (α, ω) grid, the same entries with a root, each through d
    within DY_TOL; a thread count below 1 is refused naming the value."""
    import pytest

    from wambat.errors import InputError
    from wambat.planning import PlannerSettings

    o = load_object("pingpong")
    one = build_task_table(P, o.e_d, o.e_m, D, "rk4", 1.2, 24, (-90.0, 75.0), 1.5)
    two = build_task_table(P, o.e_d, o.e_m, D, "rk4", 1.2, 24, (-90.0, 75.0), 1.5, threads=2)
    assert np.array_equal(one.alpha, two.alpha) and np.array_equal(one.spin, two.spin)
    ok = np.isfinite(one.speed)
    assert np.array_equal(ok, np.isfinite(two.speed)) and 0 < ok.sum() < ok.size
    A, S = np.meshgrid(two.alpha, two.spin, indexing="ij")
    sp = two.speed[ok]
    v = np.stack([sp * np.cos(A[ok]), sp * np.sin(A[ok])], -1)
    assert np.max(np.abs(crossing_dy(P, v, S[ok], o.e_d, o.e_m, D, 1.2))) <= DY_TOL
    with pytest.raises(InputError, match="table_threads = 0"):
        PlannerSettings(table_threads=0)
