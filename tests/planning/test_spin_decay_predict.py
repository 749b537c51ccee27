"""Planner.predict under the estimated spin decay λ: λ = 0 is the paper's constant spin bit for
bit; λ > 0 follows the closed forms and a DOP853 flight whose Magnus spin decays."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
from scipy.integrate import solve_ivp

from wambat.model.flight import acceleration
from wambat.model.flight.spin_decay import decayed_rotation, mean_spin
from wambat.planning import ObjectState, flight_kernel

from .helpers import planner, true_state


def _planner(arm, predictor):
    return planner(arm, "dumbbell", "pins", 2.6, incoming_predictor=predictor)


def test_zero_decay_is_the_constant_spin_prediction_bit_for_bit(arm):
    pl = _planner(arm, "rk4")
    o = pl.config.obj
    state = true_state("dumbbell", 0.2, omega=11.0, theta0=0.7)
    assert state.decay_rate == 0.0
    for t_star in (0.2, 0.45, 0.71, 0.9):
        dt = t_star - state.t
        pred = pl.predict(state, t_star)
        p, v = flight_kernel.predict_one(state.position, state.velocity, state.omega, o.e_d,
                                         o.e_m, dt)
        assert np.array_equal(pred.position, p) and np.array_equal(pred.velocity, v)
        assert pred.theta == state.theta + state.omega * dt   # Algorithm 1 line 10
        assert pred.omega == state.omega
    pc = _planner(arm, "closed_form")
    pred = pc.predict(state, 0.6)
    p, v = pc.predictor.predict(state.position, state.velocity, state.omega, o.e_d, o.e_m,
                                np.array([0.6 - state.t]))
    assert np.array_equal(pred.position, p[0]) and np.array_equal(pred.velocity, v[0])
    assert pred.theta == state.theta + state.omega * (0.6 - state.t)


def test_decaying_prediction_follows_the_closed_form_and_the_integrated_flight(arm):
    pl = _planner(arm, "rk4")
    o = pl.config.obj
    rate, omega = 0.4, 11.0
    state = true_state("dumbbell", 0.2, omega=omega, theta0=0.7)
    state = ObjectState(t=state.t, position=state.position, velocity=state.velocity,
                        theta=state.theta, omega=omega, decay_rate=rate)
    t_star = 0.68
    pred = pl.predict(state, t_star)
    th, w = decayed_rotation(state.theta, omega, rate, t_star - state.t)
    assert (pred.theta, pred.omega) == (th, w)
    assert pred.omega < omega and pred.theta < state.theta + omega * (t_star - state.t) - 0.3
    # the compiled flight with a decaying Magnus spin against DOP853 of (35), ω̇ = −λω; a
    # ball's lift constant makes the spin's effect visible (the dumbbell's is 10× smaller)
    e_m, w0, lam, dt = 0.0149, 60.0, 1.0, 0.5

    def rhs(_t, y):
        a = acceleration(y[2:4], y[4], o.e_d, e_m)
        return [y[2], y[3], a[0], a[1], -lam * y[4]]

    sol = solve_ivp(rhs, (0.0, dt), [*state.position, *state.velocity, w0], method="DOP853",
                    rtol=1e-11, atol=1e-12)
    p, v = flight_kernel.predict_decaying(state.position, state.velocity, w0, lam, o.e_d,
                                          e_m, dt)
    p_const, _ = flight_kernel.predict_one(state.position, state.velocity, w0, o.e_d, e_m, dt)
    assert np.linalg.norm(p - sol.y[:2, -1]) < 1e-5          # RK4's own error level
    assert np.linalg.norm(v - sol.y[2:4, -1]) < 1e-5
    assert np.linalg.norm(p_const - sol.y[:2, -1]) > 0.01    # constant spin: > 1 cm off
    # the other predictors hold the spin constant: they get the mean spin
    pc = _planner(arm, "closed_form")
    pred_c = pc.predict(state, t_star)
    pm, _ = pc.predictor.predict(state.position, state.velocity,
                                 mean_spin(omega, rate, t_star - state.t), o.e_d, o.e_m,
                                 np.array([t_star - state.t]))
    assert np.array_equal(pred_c.position, pm[0])
    assert (pred_c.theta, pred_c.omega) == (th, w)


def test_object_state_carries_the_decay_rate():
    est = SimpleNamespace(t=0.1, position=[1.0, 0.2], velocity=[-4.0, 2.0], theta=0.3,
                          omega=9.0, converged=True, covariance=None, decay_rate=0.35)
    s = ObjectState.from_estimate(est)
    assert s.decay_rate == 0.35 and s.is_finite()
    del est.decay_rate                                    # an estimate without one: 0
    assert ObjectState.from_estimate(est).decay_rate == 0.0
    bad = ObjectState(t=0.1, position=np.zeros(2), velocity=np.ones(2), decay_rate=math.nan)
    assert not bad.is_finite()
    assert bad.without_rotation().decay_rate == 0.0
