"""Tests of wambat.model.flight: eq. (35), the reference integration, the Appendix C closed
form, the
RK4 predictor, the predictor registry and the task test of Section 6 step 2(b)ii."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from wambat.config import OBJECT_NAMES, load_object
from wambat.errors import InputError
from wambat.model.flight import (
    GRAVITY,
    acceleration,
    acceleration_jacobian,
    closed_form,
    gravity_only,
    rk4,
    rk4_trajectory,
    simulate_reference,
)
from wambat.prediction import PREDICTORS, get_predictor, task_test

G = GRAVITY
OBJECTS = {name: (load_object(name).e_d, load_object(name).e_m) for name in OBJECT_NAMES}
E_D, E_M = OBJECTS["pingpong"]


def launch_grid(speeds=(2.0, 4.0, 6.0, 8.0), n_angles=8, spins=(-60.0, 0.0, 60.0)):
    """Start velocities (S, A, W, 2) and spins (S, A, W) over speeds, directions and spins."""
    s, a, w = np.meshgrid(np.asarray(speeds), np.linspace(-np.pi, np.pi, n_angles, endpoint=False),
                          np.asarray(spins), indexing="ij")
    return np.stack([s * np.cos(a), s * np.sin(a)], axis=-1), w


def integrate_eq77(p0, v0, omega, e_d, e_m, t):
    """Independent numerical integral of eq. (77), the ODE the closed form solves exactly."""
    a, b0 = v0

    def f(tau, y):
        b = b0 - G * tau
        s = np.hypot(a, b)
        return [y[2], y[3], -e_d * s * a + e_m * omega * (G * tau - b0),
                -G - e_d * s * b + e_m * omega * a]

    sol = solve_ivp(f, (0.0, t[-1]), [*p0, *v0], t_eval=t, method="DOP853", rtol=1e-12,
                    atol=1e-14)
    return sol.y[:2].T, sol.y[2:].T


# --- eq. (35) and its Jacobian ------------------------------------------------------------------

def test_acceleration_matches_eq35_by_hand():
    """v = (3, -4), ω = 20: v̇ = (0, -g) - e_d·5·v + e_m·20·(4, 3)."""
    a = acceleration(np.array([3.0, -4.0]), 20.0, 0.1, 0.01)
    assert a == pytest.approx([-0.1 * 5 * 3 + 0.2 * 4, -G + 0.1 * 5 * 4 + 0.2 * 3], abs=1e-14)


def test_jacobian_matches_finite_differences():
    """∂v̇/∂v of eq. (91) equals central differences of (35) on random velocities and spins."""
    rng = np.random.default_rng(42)
    v = rng.uniform(-8, 8, (50, 2))
    w = rng.uniform(-60, 60, 50)
    J = acceleration_jacobian(v, w, E_D, E_M)
    h = 1e-6
    num = np.stack([(acceleration(v + h * e, w, E_D, E_M) - acceleration(v - h * e, w, E_D, E_M))
                    / (2 * h) for e in np.eye(2)], axis=-1)
    assert np.max(np.abs(J - num)) < 1e-7


def test_jacobian_at_rest_is_the_magnus_rotation():
    """At v = 0 the drag part vanishes (limit of ‖v‖U + vvᵀ/‖v‖) and no NaN appears."""
    J = acceleration_jacobian(np.zeros(2), 30.0, E_D, E_M)
    assert np.array_equal(J, E_M * 30.0 * np.array([[0.0, -1.0], [1.0, 0.0]]))


# --- reference integration ----------------------------------------------------------------------

def test_reference_without_air_is_the_parabola():
    """With e_d = e_m = 0 the reference equals (32) to integration accuracy."""
    v0, w = launch_grid()
    t = np.linspace(0.0, 0.8, 9)
    p, v = simulate_reference([0.3, 1.0], v0, w, 0.0, 0.0, t)
    pg, vg = gravity_only([0.3, 1.0], v0, w, 0.0, 0.0, t)
    assert p.shape == v0.shape[:-1] + (9, 2)
    assert np.max(np.abs(p - pg)) < 1e-10 and np.max(np.abs(v - vg)) < 1e-10


def test_reference_matches_an_independent_solver_and_is_exact_at_zero():
    """Batch DOP853 reference vs scipy Radau per state (rtol 1e-12), times in any order."""
    rng = np.random.default_rng(42)
    v0 = rng.uniform(-8, 8, (5, 2))
    w = rng.uniform(-60, 60, 5)
    t = np.array([0.5, 0.0, 0.8, 0.2])
    p, v = simulate_reference([0.0, 1.0], v0, w, E_D, E_M, t)
    assert np.array_equal(p[:, 1], np.broadcast_to([0.0, 1.0], (5, 2)))
    assert np.array_equal(v[:, 1], v0)
    for i in range(5):
        def f(_, y, i=i):
            return np.concatenate([y[2:], acceleration(y[2:], w[i], E_D, E_M)])
        sol = solve_ivp(f, (0, 0.8), [0.0, 1.0, *v0[i]], t_eval=np.sort(t), method="Radau",
                        rtol=1e-12, atol=1e-13)
        order = np.argsort(t)
        assert np.max(np.abs(sol.y[:2].T - p[i, order])) < 1e-8


# --- closed form (Appendix C) -------------------------------------------------------------------

STARTS = [(5.0, 3.0), (0.0, 3.0), (0.0, -5.0), (1e-12, -3.0), (1e-3, -8.0), (-4.0, 2.0),
          (3.0, 0.0), (2.0, -7.5), (0.0, 0.0)]


@pytest.mark.parametrize("v0", STARTS)
def test_closed_form_solves_eq77_exactly(v0):
    """(80), (85) are the exact solution of (77), incl. v_ox = 0 and steep descents
    (ṽ_oy + ‖ṽ‖ → 0), where the printed logarithm would be ln 0 or lose all digits."""
    t = np.linspace(0.0, 0.8, 17)
    p, v = closed_form([0.1, 0.2], v0, 25.0, E_D, E_M, t)
    p_ref, v_ref = integrate_eq77((0.1, 0.2), v0, 25.0, E_D, E_M, t)
    assert np.all(np.isfinite(p)) and np.all(np.isfinite(v))
    assert np.max(np.abs(p - p_ref)) < 1e-9 and np.max(np.abs(v - v_ref)) < 1e-9


def test_closed_form_solves_eq77_on_random_launches():
    """Seeded sweep: 40 random launches (|v| ≤ 8 m/s, |ω| ≤ 60, Table 2 coefficients), closed
    form vs one DOP853 integration of (77) for all of them, to 1e-9."""
    rng = np.random.default_rng(42)
    n = 40
    v0, w = rng.uniform(-8, 8, (n, 2)), rng.uniform(-60, 60, n)
    obj = rng.integers(0, 3, n)
    e_d = np.array([OBJECTS[k][0] for k in OBJECT_NAMES])[obj]
    e_m = np.array([OBJECTS[k][1] for k in OBJECT_NAMES])[obj]
    t = np.linspace(0.0, 0.8, 9)

    def f(tau, y):
        y = y.reshape(n, 4)
        b = v0[:, 1] - G * tau
        s = np.hypot(v0[:, 0], b)
        acc = np.stack([-e_d * s * v0[:, 0] - e_m * w * b, -G - e_d * s * b + e_m * w * v0[:, 0]],
                       -1)
        return np.concatenate([y[:, 2:], acc], axis=1).reshape(-1)

    y0 = np.concatenate([np.zeros((n, 2)), v0], axis=1).reshape(-1)
    sol = solve_ivp(f, (0, 0.8), y0, t_eval=t, method="DOP853", rtol=1e-12, atol=1e-14)
    ref = sol.y.T.reshape(len(t), n, 4).swapaxes(0, 1)
    p, v = closed_form([0.0, 0.0], v0, w, e_d, e_m, t)
    assert np.max(np.abs(p - ref[..., :2])) < 1e-9 and np.max(np.abs(v - ref[..., 2:])) < 1e-9


def test_closed_form_is_continuous_at_vertical_launch():
    """v_ox = 0 (the ln term's coefficient vanishes) is the limit of v_ox → 0 from both sides."""
    t = np.linspace(0.0, 0.8, 9)
    vx = np.array([0.0, 1e-300, -1e-300, 1e-9, -1e-9])
    p, v = closed_form([0.0, 0.0], np.stack([vx, np.full(5, -6.0)], -1), 10.0, E_D, E_M, t)
    assert np.max(np.abs(p - p[0])) < 1e-8 and np.max(np.abs(v - v[0])) < 1e-8


def test_closed_form_matches_reference_to_second_order():
    """p_closed - p_ref = O(t³) (so error/t² → 0) and v_closed - v_ref = O(t²) as t → 0."""
    rng = np.random.default_rng(42)
    v0 = rng.uniform(-8, 8, (20, 2))
    w = rng.uniform(-60, 60, 20)
    ts = np.array([1e-1, 1e-2, 1e-3])
    p_err, v_err = [], []
    for t in ts:
        p, v = closed_form([0.0, 0.0], v0, w, E_D, E_M, [t])
        pr, vr = simulate_reference([0.0, 0.0], v0, w, E_D, E_M, [t])
        p_err.append(np.max(np.abs(p - pr)))
        v_err.append(np.max(np.abs(v - vr)))
    p_err, v_err = np.array(p_err), np.array(v_err)
    assert np.all(np.diff(p_err / ts**2) < 0) and p_err[-1] / ts[-1] ** 2 < 1e-2
    cubic = p_err / ts**3  # constant for an O(t³) error
    assert cubic[2] == pytest.approx(cubic[1], rel=0.1) and cubic[1] < 20
    quad = v_err / ts**2
    assert quad[2] == pytest.approx(quad[1], rel=0.1)


def test_closed_form_is_the_paper_approximation_not_the_truth():
    """Pins the measured size of the closed form's error for the ball (docs/flight.md): a few cm
    after 0.6 s for typical batted flights (5 m/s, 40°, no spin)."""
    v0 = 5.0 * np.array([np.cos(0.7), np.sin(0.7)])
    p, _ = closed_form([0.0, 0.0], v0, 0.0, E_D, E_M, [0.6])
    pr, _ = simulate_reference([0.0, 0.0], v0, 0.0, E_D, E_M, [0.6])
    assert 0.005 < np.linalg.norm(p - pr) < 0.1


def test_gravity_only_is_eq32():
    p, v = gravity_only([1.0, 2.0], [3.0, 4.0], 0.0, 0.0, 0.0, [0.0, 0.5])
    assert np.allclose(p[1], [1 + 1.5, 2 + 2 - 0.5 * G * 0.25])
    assert np.allclose(v[1], [3.0, 4 - 0.5 * G])


# --- RK4 and the registry -----------------------------------------------------------------------

@pytest.mark.parametrize("obj", OBJECT_NAMES)
def test_rk4_within_1mm_over_08s(obj):
    """The accurate predictor stays within 1 mm (measured: a few µm) of the reference over
    0.8 s at 2-8 m/s, 8 directions and spins -60, 0, 60 rad/s for every Table 2 object."""
    e_d, e_m = OBJECTS[obj]
    v0, w = launch_grid()
    t = np.linspace(0.0, 0.8, 81)
    p, v = rk4([0.0, 1.0], v0, w, e_d, e_m, t)
    pr, vr = simulate_reference([0.0, 1.0], v0, w, e_d, e_m, t)
    err = np.max(np.linalg.norm(p - pr, axis=-1))
    assert err < 1e-3
    assert err < 2e-5  # what the default 0.05 s step gives (docs/flight.md)
    assert np.max(np.abs(v - vr)) < 1e-3


def test_rk4_error_is_fourth_order_in_the_step():
    """Halving the RK4 step divides the error by about 2⁴ (the dense output is 5th order)."""
    v0, w = launch_grid(speeds=(8.0,), n_angles=4, spins=(60.0,))
    t = np.linspace(0.0, 0.8, 33)
    pr, _ = simulate_reference([0.0, 0.0], v0, w, E_D, E_M, t)
    errs = [np.max(np.abs(rk4([0.0, 0.0], v0, w, E_D, E_M, t, max_step=h)[0] - pr))
            for h in (0.2, 0.1)]
    assert 8 < errs[0] / errs[1] < 40


@pytest.mark.parametrize("name", list(PREDICTORS))
def test_every_predictor_returns_the_initial_state_exactly_at_t0(name):
    rng = np.random.default_rng(42)
    p0, v0 = rng.uniform(-2, 2, (7, 2)), rng.uniform(-8, 8, (7, 2))
    p, v = get_predictor(name).predict(p0, v0, 30.0, E_D, E_M, [0.0, 0.3])
    assert p.shape == (7, 2, 2) and v.shape == (7, 2, 2)
    assert np.array_equal(p[:, 0], p0) and np.array_equal(v[:, 0], v0)


@pytest.mark.parametrize("name", list(PREDICTORS))
def test_predictor_per_state_times_match_shared_times(name):
    """t of shape (N, T) (per-state times) gives the same as a shared (T,) grid."""
    rng = np.random.default_rng(42)
    v0 = rng.uniform(-8, 8, (6, 2))
    t = np.linspace(0, 0.7, 8)
    pred = get_predictor(name)
    p1, v1 = pred.predict([0.0, 0.0], v0, 10.0, E_D, E_M, t)
    p2, v2 = pred.predict([0.0, 0.0], v0, 10.0, E_D, E_M, np.tile(t, (6, 1)))
    assert np.allclose(p1, p2, atol=1e-12) and np.allclose(v1, v2, atol=1e-12)
    traj = pred.trajectory([0.0, 0.0], v0, 10.0, E_D, E_M, 0.7)
    p3, _ = traj(t[::-1])
    assert np.allclose(p3[:, ::-1], p1, atol=1e-12)


@pytest.mark.parametrize("name", list(PREDICTORS))
def test_times_may_carry_their_own_batch_axes(name):
    """One start state, times (3, 4): the output is (3, 4, 2), row i equal to predicting t[i]."""
    t = np.array([[0.0, 0.1, 0.2, 0.3], [0.0, 0.2, 0.4, 0.6], [0.1, 0.3, 0.5, 0.7]])
    pred = get_predictor(name)
    p, v = pred.predict([0.0, 1.0], [4.0, 3.0], 20.0, E_D, E_M, t)
    assert p.shape == (3, 4, 2) and v.shape == (3, 4, 2)
    for i in range(3):
        pi, _ = pred.predict([0.0, 1.0], [4.0, 3.0], 20.0, E_D, E_M, t[i])
        assert np.allclose(p[i], pi, atol=2e-5)


def test_rk4_trajectory_dense_output_between_nodes():
    """The dense output between RK4 nodes is as accurate as at the nodes (< 20 µm)."""
    v0, w = launch_grid(n_angles=4)
    traj = rk4_trajectory([0.0, 0.0], v0, w, E_D, E_M, 0.8)
    t = np.linspace(0.0, 0.8, 97)[1::2]  # mostly off the nodes
    pr, vr = simulate_reference([0.0, 0.0], v0, w, E_D, E_M, t)
    p, v = traj(t)
    assert np.max(np.abs(p - pr)) < 2e-5 and np.max(np.abs(v - vr)) < 1e-4


def test_unknown_predictor_lists_valid_names():
    with pytest.raises(InputError, match=r"predictor = 'euler' is not one of \['closed_form', "
                                         r"'gravity', 'rk4'\]"):
        get_predictor("euler")


# --- task test (Section 6 step 2(b)ii) ----------------------------------------------------------

def _dense_crossing(p0, v0, w, d_x, t_max=1.0, n=40001):
    """First crossing of x = d_x by the reference, linear interpolation on a dense grid."""
    t = np.linspace(0.0, t_max, n)
    p, _ = simulate_reference(p0, v0, w, E_D, E_M, t)
    f = p[..., 0] - d_x
    change = np.sign(f[:, :-1]) != np.sign(f[:, 1:])
    found = change.any(axis=1)
    i = np.argmax(change, axis=1)
    r = np.arange(len(i))
    tc = t[i] - f[r, i] * (t[1] - t[0]) / (f[r, i + 1] - f[r, i])
    return found, np.where(found, tc, np.nan)


def test_task_test_crossing_matches_dense_reference():
    """rk4: crossing time within 1e-6 s and q_y - d_y within 20 µm of the dense reference."""
    rng = np.random.default_rng(42)
    n = 200
    speed, ang = rng.uniform(2, 8, n), rng.uniform(-0.5, 1.2, n)
    v0 = np.stack([speed * np.cos(ang), speed * np.sin(ang)], -1)
    w = rng.uniform(-60, 60, n)
    d = np.array([1.5, 0.2])
    c = task_test([0.0, 0.0], v0, w, E_D, E_M, d, 1.0, predictor="rk4")
    found, tc = _dense_crossing([0.0, 0.0], v0, w, d[0])
    assert np.array_equal(c.found, found) and 100 < found.sum() < n
    assert np.nanmax(np.abs(c.t - tc)) < 1e-6
    assert np.max(np.abs(c.p[found, 0] - d[0])) < 1e-9
    p_ref, _ = simulate_reference([0.0, 0.0], v0[found], w[found], E_D, E_M, [0.0])
    y_ref = np.array([simulate_reference([0.0, 0.0], v0[i], w[i], E_D, E_M, [tc[i]])[0][0, 1]
                      for i in np.flatnonzero(found)[:20]])
    assert np.max(np.abs(c.dy[found][:20] - (y_ref - d[1]))) < 2e-5
    assert np.all(c.sign[found] == np.sign(c.dy[found]))


@pytest.mark.parametrize("name", list(PREDICTORS))
def test_task_test_root_is_a_root_of_the_predictor(name):
    """For every predictor, q_x(t) = d_x at the returned t, q_y - d_y is its own q_y there, and
    no earlier sample of the predictor reaches d_x (first crossing)."""
    rng = np.random.default_rng(7)
    v0 = np.stack([rng.uniform(1, 8, 50), rng.uniform(-3, 6, 50)], -1)
    w = rng.uniform(-60, 60, 50)
    c = task_test([0.0, 0.0], v0, w, E_D, E_M, [1.2, 0.0], 0.9, predictor=name)
    assert 10 < c.found.sum() < 50
    traj = get_predictor(name).trajectory([0.0, 0.0], v0[c.found], w[c.found], E_D, E_M, 0.9)
    p, _ = traj(c.t[c.found][:, None])
    assert np.max(np.abs(p[:, 0, 0] - 1.2)) < 1e-9
    assert np.allclose(p[:, 0, 1], c.dy[c.found], atol=1e-12)
    before = c.t[c.found][:, None] * np.linspace(0.0, 0.999, 2001)
    assert np.all(traj(before)[0][..., 0] < 1.2)


def test_task_test_flags_no_crossing():
    """A trajectory moving away from d, or too short in time, is flagged, not an exception."""
    c = task_test([0.0, 0.0], [[-3.0, 2.0], [1.0, 2.0], [5.0, 1.0]], 0.0, E_D, E_M, [1.5, 0.2],
                  [1.0, 0.5, 1.0])
    assert c.found.tolist() == [False, False, True]
    assert np.isnan(c.t[:2]).all() and np.isnan(c.dy[:2]).all() and c.sign[:2].tolist() == [0, 0]
    assert np.isnan(c.p[:2]).all() and np.isfinite(c.t[2])


def test_task_test_sign_says_whether_target_is_below():
    c = task_test([0.0, 0.0], [[4.0, 4.0], [4.0, 4.0]], 0.0, E_D, E_M, [[1.0, 0.0], [1.0, 3.0]],
                  1.0)
    assert c.sign.tolist() == [1, -1] and c.dy[0] > 0 > c.dy[1]


# --- bad input ----------------------------------------------------------------------------------

@pytest.mark.parametrize("kwargs, message", [
    ({"p0": [np.nan, 0.0]}, r"p0 = \[nan  0.\] must be finite"),
    ({"v0": [1.0, 2.0, 3.0]}, r"v0 has shape \(3,\), expected trailing shape \(2\)"),
    ({"e_d": -0.1}, r"e_d = -0.1 must be >= 0"),
    ({"t": [0.0, -0.2]}, r"t = \[ 0.  -0.2\] must be >= 0"),
])
@pytest.mark.parametrize("name", list(PREDICTORS))
def test_bad_input_raises_input_error_naming_the_value(name, kwargs, message):
    args = {"p0": [0.0, 0.0], "v0": [3.0, 2.0], "omega": 0.0, "e_d": E_D, "e_m": E_M,
            "t": [0.0, 0.5], **kwargs}
    with pytest.raises(InputError, match=message):
        get_predictor(name).predict(**args)
    with pytest.raises(InputError, match=message):
        simulate_reference(**args)


def test_task_test_bad_horizon():
    with pytest.raises(InputError, match=r"t_max = 0.0 must be > 0"):
        task_test([0, 0], [3, 2], 0.0, E_D, E_M, [1, 0], 0.0)
