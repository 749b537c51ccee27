"""The compiled RK4 of (35) against its NumPy reference `rk4.py` and a fine-step solve_ivp."""

from __future__ import annotations

import importlib
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from wambat.config import OBJECT_NAMES, load_object
from wambat.errors import InputError
from wambat.model.flight import acceleration
from wambat.model.flight import rk4_numba as compiled
from wambat.model.flight._inputs import flight_inputs
from wambat.prediction import PREDICTORS, task_test
from wambat.prediction.predictors import _rk4_evaluator

reference = importlib.import_module("wambat.model.flight.rk4")   # the package exports rk4()
_JIT = compiled.available() and not compiled.numba.config.DISABLE_JIT   # compiled kernels


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    """Bit for bit when compiled; to 1e-12 on the plain-Python fallback (its math.hypot)."""
    if _JIT:
        return bool(np.array_equal(a, b, equal_nan=True))
    return bool(np.allclose(a, b, rtol=0.0, atol=1e-12, equal_nan=True))


def _states(rng: np.random.Generator, k: int):
    """Random start states: positions in ±1 m, 2-8 m/s in any direction, |ω| ≤ 60 rad/s."""
    speed, angle = rng.uniform(2.0, 8.0, k), rng.uniform(-np.pi, np.pi, k)
    v = np.stack([speed * np.cos(angle), speed * np.sin(angle)], -1)
    return rng.uniform(-1.0, 1.0, (k, 2)), v, rng.uniform(-60.0, 60.0, k)


@pytest.mark.parametrize("name", OBJECT_NAMES)
def test_nodes_and_predictions_match_the_numpy_rk4(name):
    """Same nodes and the same interpolated p, v as rk4.py to ≤ 1e-9 m; compiled, bit for bit
    (numba's hypot is the C library's, as NumPy's; Python's math.hypot rounds otherwise)."""
    o = load_object(name)
    p, v, w = _states(np.random.default_rng(1), 400)
    t = np.sort(np.random.default_rng(2).uniform(0.0, 1.5, 37))
    p_ref, v_ref = reference.rk4(p, v, w, o.e_d, o.e_m, t)
    p_c, v_c = compiled.rk4(p, v, w, o.e_d, o.e_m, t)
    assert np.max(np.abs(p_c - p_ref)) <= 1e-9 and np.max(np.abs(v_c - v_ref)) <= 1e-9
    assert _same(p_c, p_ref) and _same(v_c, v_ref)
    fi = flight_inputs(p, v, w, o.e_d, o.e_m)
    t_end = np.random.default_rng(3).uniform(0.0, 1.2, 400)
    a, b = reference.integrate(fi, t_end, 0.05, 9.81), compiled.integrate(fi, t_end, 0.05, 9.81)
    for x, y in ((a.h, b.h), (a.p, b.p), (a.v, b.v), (a.a, b.a)):
        assert _same(x, y)


def test_batch_shapes_and_per_state_times_follow_rk4():
    """Leading batch axes, times with batch axes of their own, t = 0 exact, as rk4.py."""
    o = load_object("square")
    rng = np.random.default_rng(4)
    p, v, w = _states(rng, 12)
    p, v, w = p.reshape(3, 4, 2), v.reshape(3, 4, 2), w.reshape(3, 4)
    t = np.sort(rng.uniform(0.0, 0.9, (3, 4, 5)), axis=-1)
    t[..., 0] = 0.0
    p_c, v_c = compiled.rk4(p, v, w, o.e_d, o.e_m, t)
    p_r, v_r = reference.rk4(p, v, w, o.e_d, o.e_m, t)
    assert p_c.shape == (3, 4, 5, 2) and _same(p_c, p_r) and _same(v_c, v_r)
    assert np.array_equal(p_c[..., 0, :], p) and np.array_equal(v_c[..., 0, :], v)


@pytest.mark.parametrize("name", OBJECT_NAMES)
def test_within_its_error_of_a_fine_step_solve_ivp(name):
    """Over 0.8 s, 2-8 m/s, |ω| ≤ 60 rad/s: within 10 µm of DOP853 at max_step 1 ms
    (the rk4 module's ≈ 4 µm claim), and not exact (an independent reference)."""
    o = load_object(name)
    p, v, w = _states(np.random.default_rng(5), 20)
    t = np.linspace(0.0, 0.8, 9)
    p_c, _ = compiled.rk4(p, v, w, o.e_d, o.e_m, t)
    err = []
    for i in range(p.shape[0]):
        def rhs(_, y, i=i):
            return np.concatenate([y[2:], acceleration(y[2:], float(w[i]), o.e_d, o.e_m)])
        sol = solve_ivp(rhs, (0.0, 0.8), np.concatenate([p[i], v[i]]), method="DOP853",
                        t_eval=t, max_step=1e-3, rtol=1e-12, atol=1e-12)
        err.append(np.max(np.linalg.norm(sol.y[:2].T - p_c[i], axis=-1)))
    assert 1e-9 < max(err) < 1e-5


def _numpy_rk4(monkeypatch):
    """The registry's rk4 predictor on the NumPy path (no compiled crossing or nodes)."""
    pred = PREDICTORS["rk4"]

    def evaluator(fi, t_end, g):
        return reference.integrate(fi, t_end, reference.DEFAULT_MAX_STEP, g)

    monkeypatch.setitem(PREDICTORS, "rk4", replace(pred, crossing=None, evaluator=evaluator))


@pytest.mark.parametrize("name", OBJECT_NAMES)
def test_task_test_crossing_matches_the_numpy_search(monkeypatch, name):
    """task_test with the compiled first crossing against its NumPy search: the same found,
    t, p, v (to 1e-12) on flights that do and do not cross, two grids and horizons."""
    o = load_object(name)
    p, v, w = _states(np.random.default_rng(6), 300)
    d = np.array([0.6, 0.2])
    fast = [task_test(p, v, w, o.e_d, o.e_m, d, t_max, predictor="rk4", n_grid=n)
            for t_max, n in ((1.2, 24), (0.7, 64))]
    _numpy_rk4(monkeypatch)
    slow = [task_test(p, v, w, o.e_d, o.e_m, d, t_max, predictor="rk4", n_grid=n)
            for t_max, n in ((1.2, 24), (0.7, 64))]
    for a, b in zip(fast, slow, strict=True):
        assert np.array_equal(a.found, b.found) and 50 < a.found.sum() < 250
        assert np.array_equal(a.sign, b.sign)
        for x, y in ((a.t, b.t), (a.dy, b.dy), (a.p, b.p), (a.v, b.v)):
            assert np.allclose(x, y, rtol=0.0, atol=1e-12, equal_nan=True)


def test_pruning_changes_no_crossing():
    """The early stop (d_x provably out of reach) against integrating every flight to t_max:
    bitwise the same, over slow, fast, spinning, rising and falling flights."""
    o = load_object("pingpong")
    rng = np.random.default_rng(7)
    k = 3000
    speed, angle = rng.uniform(0.5, 20.0, k), rng.uniform(-1.2, 1.5, k)
    v = np.stack([speed * np.cos(angle), speed * np.sin(angle)], -1)
    fi = flight_inputs(np.array([0.3, 0.4]), v, rng.uniform(-400.0, 400.0, k), o.e_d, o.e_m)
    full = compiled.first_crossing(fi, 2.5, 1.2, 24, 1e-10, 60)
    pruned = compiled.first_crossing(fi, 2.5, 1.2, 24, 1e-10, 60, prune=True)
    assert np.array_equal(full.t, pruned.t, equal_nan=True)
    assert np.array_equal(full.p, pruned.p, equal_nan=True)
    assert 0.2 < 1.0 - full.found.mean() < 0.9          # both kinds of flight are present


def test_registry_predictor_is_the_compiled_twin_and_validates():
    """PREDICTORS['rk4'] runs the compiled path (same numbers as rk4.py) and refuses bad
    input with the reference's messages."""
    assert compiled.available()
    o = load_object("dumbbell")
    p, v, w = _states(np.random.default_rng(8), 5)
    t = np.array([0.0, 0.3, 0.61])
    assert _same(PREDICTORS["rk4"].predict(p, v, w, o.e_d, o.e_m, t)[0],
                 reference.rk4(p, v, w, o.e_d, o.e_m, t)[0])
    traj = _rk4_evaluator(flight_inputs(p, v, w, o.e_d, o.e_m), np.full(5, 0.61), 9.81)
    assert _same(traj(t)[0], reference.rk4(p, v, w, o.e_d, o.e_m, t)[0])
    for args, message in (((p[0], [np.nan, 1.0], 0.0, 0.1, 0.0, t), "v0"),
                          ((p[0], v[0], 0.0, -0.1, 0.0, t), "e_d"),
                          ((p[0], v[0], 0.0, 0.1, 0.0, [-0.1]), "t"),
                          ((p[0], v[0], 0.0, 0.1, 0.0, [11.0]), "MAX_HORIZON")):
        with pytest.raises(InputError, match=message):
            PREDICTORS["rk4"].predict(*args)
    with pytest.raises(InputError, match="max_step"):
        compiled.rk4(p[0], v[0], 0.0, 0.1, 0.0, t, max_step=0.0)
