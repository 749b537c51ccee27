"""The batch MAP estimator (`wambat.estimation.batch`), its chain (`real_batch`), the linearized
error parts of the floor (`floor.error_parts`) and the walk and drift rates from split fits
(`walk`).

Model flights of (35) (seeded): the MAP fit recovers the truth, its Laplace covariance at the
target equals the Cramér–Rao bound computed independently by `floor.bound` and describes the
spread of fits over noise draws; the error parts add up to the nonlinear fit's error; the
batch chain equals the EKF chain; constant coefficients give a walk rate of about 0.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.stats import chi2

from wambat.errors import InputError
from wambat.estimation.batch import _drifting, _positions, _prior_rows, map_fit, predict
from wambat.estimation.floor import bound, error_parts
from wambat.estimation.real_batch import batch_chain, noise_dof_from_flights
from wambat.estimation.real_chain import (
    ChainFlight,
    ChainSettings,
    effective_settings,
    predictive_prior,
    run_chain,
)
from wambat.estimation.walk import (
    SplitDrift,
    leave_one_out_drift_rates,
    leave_one_out_walk_rates,
    split_drift,
)
from wambat.model.flight import acceleration, rk4_trajectory

E_D, K, SD_ED, SD_K = 0.11, -0.2, 0.003, 0.01
FPS = 180.0
T = np.arange(0.0, 0.42, 1 / FPS)
THETA = np.array([0.0, 0.3, 4.8, 1.6, E_D, K])
PRIOR = (E_D, SD_ED, K, SD_K)
T_PLAN = 0.15


def _truth(theta=THETA):
    return rk4_trajectory(theta[:2], theta[2:4], 1.0, theta[4], theta[5], T[-1], max_step=0.002)


def _used():
    return np.flatnonzero(T[:-1] <= T_PLAN + 1e-9)


@pytest.mark.parametrize("tau", [(0.0, 0.0), (0.008, 0.004)])
def test_the_map_fit_recovers_a_model_flight_and_its_covariance_is_the_bound(tau):
    z = _truth()(T)[0]
    var = np.full((T.size, 2), 2e-6)
    idx = _used()
    fit = map_fit(T[idx], z[idx], var[idx], PRIOR, tau)
    assert np.allclose(fit.theta[:4], THETA[:4], atol=1e-6)
    assert np.allclose(fit.theta[4:], THETA[4:], atol=1e-6)
    assert fit.gated == 0 and fit.chi2 < 1e-6
    p, _, P = predict(fit, T[-1])
    assert np.linalg.norm(p - z[-1]) < 1e-6
    C_T = bound(T, z, var, THETA, (SD_ED, SD_K), T_PLAN, "", tau).covariance
    assert np.allclose(P[:2, :2], C_T, rtol=0.02, atol=0.0)


def test_the_laplace_covariance_describes_the_spread_over_noise_and_prior_draws():
    rng = np.random.default_rng(3)
    idx, nees, nees_theta = _used(), [], []
    for _ in range(40):   # a Bayesian covariance: θ drawn from the prior, then the noise
        theta = THETA + np.array([0, 0, 0, 0, SD_ED, SD_K]) * rng.normal(size=6)
        truth = _truth(theta)(T)[0]
        z = truth + rng.normal(0.0, 1.5e-3, truth.shape)
        fit = map_fit(T[idx], z[idx], np.full(idx.size, 2.25e-6), PRIOR)
        p, _, P = predict(fit, T[-1])
        d, e = p - truth[-1], fit.theta - theta
        nees.append(d @ np.linalg.solve(P[:2, :2], d))
        nees_theta.append(e @ np.linalg.solve(fit.covariance, e))
    lo, hi = chi2.ppf([0.005, 0.995], 6 * 40) / 40     # 99 % band of the mean of 40 χ²₆
    assert lo < np.mean(nees_theta) < hi               # measured 6.18 (band 4.68-7.50)
    assert 1.0 < np.mean(nees) < 3.0                   # χ²₂ at the target: measured 1.3
    #   (1.8 over 450 draws of three seeds: the Laplace covariance slightly pessimistic there)


def test_a_student_prior_pulls_a_far_flight_less_and_tends_to_the_normal_one():
    u = np.linspace(-6, 6, 13)
    assert np.allclose(_prior_rows(u, 5.0) ** 2, 6.0 * np.log1p(u * u / 5.0))
    theta = THETA.copy()
    theta[5] = K + 5 * SD_K                          # the flight's k 5 σ from the class
    z = _truth(theta)(T)[0]
    idx = np.arange(T.size - 1)   # the whole flight: samples that inform k (at 0.15 s they
    var = np.full(idx.size, 2.25e-6)  # hardly do, and both fits stay at the prior's mode)
    normal = map_fit(T[idx], z[idx], var, PRIOR)
    student = map_fit(T[idx], z[idx], var, PRIOR, prior_dof=4.0)
    wide = map_fit(T[idx], z[idx], var, PRIOR, prior_dof=1e9)
    assert abs(student.theta[5] - theta[5]) < 0.8 * abs(normal.theta[5] - theta[5])
    assert np.allclose(wide.theta, normal.theta, atol=1e-7)


def test_the_error_parts_add_up_to_the_map_fit_s_error():
    rng = np.random.default_rng(5)
    theta = THETA.copy()
    theta[4:] += (1.5 * SD_ED, -2 * SD_K)             # away from the class prior
    truth = _truth(theta)(T)[0]
    z = truth + rng.normal(0.0, 1e-3, truth.shape)
    var = np.full((T.size, 2), 1e-6)
    parts = error_parts(T, z, var, theta, PRIOR, T_PLAN, target=truth[-1])
    fit = map_fit(T[_used()], z[_used()], var[_used()], PRIOR)
    err = predict(fit, T[-1])[0] - truth[-1]
    assert np.linalg.norm(parts.model_error) < 1e-6
    assert np.linalg.norm(parts.error - err) < 0.05 * np.linalg.norm(err)
    assert np.linalg.norm(parts.prior_part) > 1e-3    # the prior's pull is there
    C_T = bound(T, z, var, theta, (SD_ED, SD_K), T_PLAN).covariance
    assert np.allclose(parts.noise_covariance + parts.prior_covariance, C_T, rtol=1e-6)


def _flights(n=4, seed=7):
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        e_d, k = E_D + SD_ED * rng.normal(), K + SD_K * rng.normal()
        traj = rk4_trajectory([0.0, 0.3 + 0.01 * rng.normal()],
                              [4.8 + 0.05 * rng.normal(), 1.6 + 0.1 * rng.normal()],
                              1.0, e_d, k, T[-1], max_step=0.002)
        z = traj(T)[0] + rng.normal(0.0, 1e-3, (T.size, 2))
        out.append(ChainFlight(f"f{i}", T, z, E_D, K, traj, SD_ED, SD_K, e_d, k))
    return out


def test_the_batch_chain_equals_the_ekf_chain_on_model_flights():
    flights = _flights()
    s = ChainSettings(plan_times=(0.10, 0.15), residual_template=False)
    ekf = run_chain(flights, s)[0]
    batch = batch_chain(flights, s)
    assert len(batch.fit_seconds) == 2 * len(flights)
    for a, b in zip(ekf, batch.summaries, strict=True):
        assert abs(a.median_error_m - b.median_error_m) < 1e-3
        assert b.lost_tracks == 0 and 1.0 < b.mean_nis < 3.0
        assert math.isfinite(b.median_error_crb_floor_m)


def test_the_predictive_prior_widens_the_class_spread_by_the_flight_count():
    dof, widen = predictive_prior(9)
    assert dof == 8.0 and widen == pytest.approx(math.sqrt(10 / 8))
    s = effective_settings(ChainSettings(predictive_prior=True, coefficient_prior_scale=2.0), 10)
    assert s.coefficient_prior_scale == pytest.approx(2 * math.sqrt(10 / 8))
    assert effective_settings(ChainSettings(), 10) == ChainSettings()
    with pytest.raises(InputError, match="others = 2"):
        predictive_prior(2)


def test_the_walk_rate_is_the_other_flights_excess_drift_variance():
    drifts = [SplitDrift(np.array([d, 10 * d]), np.array([1e-6, 1e-4]), 0.45)
              for d in (0.01, -0.01, 0.02, 0.0, 0.5)]
    rates = leave_one_out_walk_rates(drifts)
    others = np.array([0.01, -0.01, 0.02, 0.0])        # flight 4 held out: its 0.5 unused
    expected = (np.var(others, ddof=1) - 1e-6) / (0.45 / 3)
    assert rates[4][0] == pytest.approx(expected)
    assert rates[4][1] == pytest.approx((np.var(10 * others, ddof=1) - 1e-4) / 0.15)
    assert all(r[0] > rates[4][0] for r in rates[:4])  # they see flight 4's drift
    with pytest.raises(InputError, match="2 flights"):
        leave_one_out_walk_rates(drifts[:2])


def test_constant_coefficients_show_no_drift_between_the_halves():
    f = _flights(1, seed=11)[0]
    d = split_drift(f.t, f.z)
    assert np.all(np.abs(d.delta) < 4 * np.sqrt(d.variance))
    with pytest.raises(InputError, match="each half needs"):
        split_drift(f.t[:10], f.z[:10])


@pytest.mark.parametrize("kwargs, needle", [
    ({"prior": (E_D, 0.0, K, SD_K)}, "prior σ of e_d"),
    ({"tau": (-1.0, 0.0)}, "tau"),
    ({"prior_dof": 0.0}, "prior_dof"),
])
def test_bad_inputs_to_the_map_fit_are_refused_naming_them(kwargs, needle):
    z = _truth()(T)[0]
    args = {"prior": PRIOR} | kwargs
    with pytest.raises(InputError, match=needle):
        map_fit(T[:20], z[:20], np.full(20, 1e-6), **args)
    with pytest.raises(InputError, match="n >= 4"):
        map_fit(T[:3], z[:3], np.full(3, 1e-6), PRIOR)


def test_the_chain_with_the_derived_walk_rate_runs_and_stays_near_the_plain_chain():
    flights = _flights()   # constant coefficients: the derived rate is small
    s = ChainSettings(plan_times=(0.15,), residual_template=False)
    plain = run_chain(flights, s)[0][0]
    walk = run_chain(flights, ChainSettings(plan_times=(0.15,), residual_template=False,
                                            coefficient_walk_from_flights=True))[0][0]
    assert walk.lost_tracks == 0
    assert abs(walk.median_error_m - plain.median_error_m) < 1e-3


def test_the_drifting_coefficients_model_matches_an_independent_integrator():
    tau = T[::7]
    zero = _drifting(THETA[None], tau, (0.0, 0.0))[0]
    assert np.abs(zero - _positions(THETA[None], tau)).max() < 1e-8
    rate = (0.05, 0.3)

    def rhs(t, x):
        a = acceleration(x[2:], 1.0, THETA[4] + rate[0] * t, THETA[5] + rate[1] * t)
        return np.concatenate([x[2:], a])
    ref = solve_ivp(rhs, (0.0, tau[-1]), THETA[:4], t_eval=tau, rtol=1e-11, atol=1e-12).y[:2].T
    p = _drifting(THETA[None], tau, rate)[0][0]
    assert np.abs(p - ref).max() < 1e-7
    assert np.abs(p - _positions(THETA[None], tau)[0]).max() > 1e-3   # the drift matters


def test_the_drift_rate_is_the_other_flights_mean_change_per_half_span():
    drifts = [SplitDrift(np.array([d, -d]), np.zeros(2), 0.4) for d in (0.01, 0.03, 0.5)]
    r = leave_one_out_drift_rates(drifts)
    assert r[2][0] == pytest.approx(0.02 / 0.2) and r[2][1] == pytest.approx(-0.02 / 0.2)
    assert r[2][2] == pytest.approx(0.2)


def test_student_noise_degrees_of_freedom_are_recovered_from_other_flights():
    rng = np.random.default_rng(9)
    flights = []
    for i, f in enumerate(_flights(5, seed=13)):
        noise = 1e-3 * rng.standard_t(4.0, (T.size, 2))
        flights.append(ChainFlight(f"t{i}", T, f.own(T)[0] + noise, E_D, K, f.own, SD_ED, SD_K,
                                   f.own_e_d, f.own_k))
    dofs = noise_dof_from_flights(flights)
    assert all(3.0 < nu < 6.5 for nu in dofs), dofs
    z = flights[0].z
    fit = map_fit(T[:40], z[:40], np.full(40, 2e-6), PRIOR, noise_dof=4.0)
    assert np.linalg.norm(fit.theta[:2] - THETA[:2]) < 0.05
    with pytest.raises(InputError, match="noise_dof = 2.0"):
        map_fit(T[:40], z[:40], np.full(40, 2e-6), PRIOR, noise_dof=2.0)
