"""The decaying spin's closed forms (model/flight/spin_decay) against numerical integration."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from wambat.model.flight import acceleration, simulate_reference
from wambat.model.flight.spin_decay import decayed_rotation, mean_spin

CASES = [(0.3, 12.0, 0.4, 0.46), (-1.0, -9.5, 2.0, 0.7), (2.0, 15.0, 1e-9, 0.5),
         (0.0, 8.0, -0.3, 0.4), (5.0, -11.0, 0.4, 0.0), (1.0, 0.0, 0.8, 0.3)]


def _integrated(theta, omega, rate, dt):
    """(θ, ω, ∫ω) at dt of θ̇ = ω, ω̇ = −rate ω by DOP853 at tight tolerances."""
    sol = solve_ivp(lambda _t, y: [y[1], -rate * y[1]], (0.0, dt), [theta, omega],
                    method="DOP853", rtol=1e-12, atol=1e-12) if dt > 0 else None
    th, w = (theta, omega) if sol is None else (sol.y[0, -1], sol.y[1, -1])
    return th, w


@pytest.mark.parametrize("theta, omega, rate, dt", CASES)
def test_closed_form_matches_integration(theta, omega, rate, dt):
    th, w = decayed_rotation(theta, omega, rate, dt)
    th_ref, w_ref = _integrated(theta, omega, rate, dt)
    assert th == pytest.approx(th_ref, abs=1e-9)
    assert w == pytest.approx(w_ref, abs=1e-9)
    if dt > 0:   # the mean spin is the angle swept over dt
        assert mean_spin(omega, rate, dt) == pytest.approx((th_ref - theta) / dt, abs=1e-9)
    else:
        assert mean_spin(omega, rate, dt) == omega


def test_zero_rate_is_constant_spin_bit_for_bit():
    rng = np.random.default_rng(3)
    for theta, omega, dt in rng.uniform([-7, -20, 0], [7, 20, 1], size=(200, 3)):
        th, w = decayed_rotation(float(theta), float(omega), 0.0, float(dt))
        assert th == float(theta) + float(omega) * float(dt)   # Algorithm 1 line 10
        assert w == float(omega)
        assert mean_spin(float(omega), 0.0, float(dt)) == float(omega)


def test_tiny_rate_loses_no_digits():
    th, w = decayed_rotation(0.0, 10.0, 1e-14, 0.5)
    assert th == pytest.approx(5.0, rel=1e-13) and th < 5.0
    assert w == pytest.approx(10.0, rel=1e-13)


def test_mean_spin_carries_the_magnus_term():
    """A flight whose spin decays (DOP853 of (35) with ω̇ = −λω) against the same flight
    with a constant spin: the mean spin (what the constant-spin predictors are given) is
    closer than the initial spin, not exact (the position weighs the early spin more)."""
    p0, v0 = np.array([3.9, 0.35]), np.array([-4.5, 3.0])
    omega, rate, e_d, e_m, dt = 60.0, 1.0, 0.1064, 0.0149, 0.5   # a ball's e_m, exaggerated

    def rhs(_t, y):
        a = acceleration(y[2:4], y[4], e_d, e_m)             # eq. (35)
        return [y[2], y[3], a[0], a[1], -rate * y[4]]

    sol = solve_ivp(rhs, (0.0, dt), [*p0, *v0, omega], method="DOP853", rtol=1e-11,
                    atol=1e-12)
    truth = sol.y[:2, -1]
    p_mean, _ = simulate_reference(p0, v0, mean_spin(omega, rate, dt), e_d, e_m,
                                   np.array([dt]))
    p_const, _ = simulate_reference(p0, v0, omega, e_d, e_m, np.array([dt]))
    err_mean = float(np.linalg.norm(p_mean[-1] - truth))
    err_const = float(np.linalg.norm(p_const[-1] - truth))
    assert err_const > 0.01                       # the decay matters here (> 1 cm)
    assert err_mean < 0.6 * err_const             # measured: 0.035 against 0.066 m
    assert math.isfinite(err_mean)
