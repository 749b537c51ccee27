"""The Cramér–Rao floor of the chain (`wambat.estimation.floor`, issue 17)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from wambat.errors import InputError
from wambat.estimation.floor import FloorPoint, bound, summarize_floor
from wambat.estimation.real_chain import ChainFlight, ChainSettings, _estimator
from wambat.model.flight import rk4

T = np.arange(0, 100) / 179.0                 # a measured flight's frame clock [s]
THETA = np.array([0.0, 0.30, 5.8, 2.1, 0.14, -0.30])  # p₀, v₀, e_d, k at t[0]
PRIOR = (0.01, 0.1)                           # class spread of e_d, k
VAR = np.where(T < 0.13, 6e-6, 1.5e-6)       # R(t): noisier near the launcher [m²]


def model_samples() -> np.ndarray:
    p, _ = rk4(THETA[:2], THETA[2:4], 1.0, THETA[4], THETA[5], T, max_step=0.01)
    return p


@pytest.mark.parametrize("tau", [(0.0, 0.0), (0.004, 0.003)])
def test_the_bound_is_the_information_filter_s_covariance_at_the_target(tau):
    """Batch Fisher information (central-difference sensitivities, this module) against the
    recursive route: the chain's EKF (diffuse P₀, coefficients in the state with the same
    prior) fed the noise-free model samples up to t_p, its covariance predicted to the target
    (the Riccati recursion and the RK4 covariance propagation), white or AR(1) noise (the
    filter's measurement differencing). Measured: equal to 1e-4 relative on the measured
    flights' fits; asserted 1 %."""
    z = model_samples()
    flight = ChainFlight("model", T, z, THETA[4], THETA[5], lambda t: (z, z), PRIOR[0],
                         PRIOR[1])
    for t_plan in (0.10, 0.15, 0.20):
        fp = bound(T, z, VAR, THETA, PRIOR, t_plan, tau=tau)
        est = _estimator(flight, float(np.median(VAR)), ChainSettings(), tau=tau)
        i = 0
        while T[i] <= t_plan + 1e-9:
            est.update(T[i], z[i], None, float(VAR[i]))
            i += 1
        assert fp.samples == i
        ekf = est.predict(T[-1]).covariance[:2, :2]
        assert np.allclose(fp.covariance, ekf, rtol=1e-2, atol=0)
        assert np.allclose(fp.model_error, 0.0, atol=1e-6)   # the model's own flight


def test_more_samples_and_less_noise_lower_the_bound_and_per_coordinate_noise_is_taken():
    z = model_samples()
    rms = [bound(T, z, VAR, THETA, PRIOR, t).crb_rms_m for t in (0.10, 0.15, 0.20, 0.25)]
    assert all(a > b for a, b in zip(rms, rms[1:], strict=False))
    quiet = bound(T, z, VAR / 4.0, THETA, PRIOR, 0.15)
    loud_x = bound(T, z, np.stack([4.0 * VAR, VAR], axis=1), THETA, PRIOR, 0.15)
    base = bound(T, z, VAR, THETA, PRIOR, 0.15)
    assert quiet.crb_rms_m < base.crb_rms_m < loud_x.crb_rms_m
    # a wider coefficient prior can only raise it
    assert bound(T, z, VAR, THETA, (0.05, 0.5), 0.15).crb_rms_m > base.crb_rms_m


def test_the_miss_of_the_own_fit_at_the_target_is_the_model_error():
    z = model_samples().copy()
    z[-1] += (0.003, -0.004)
    fp = bound(T, z, VAR, THETA, PRIOR, 0.15)
    assert np.allclose(fp.model_error, (-0.003, 0.004), atol=1e-6)
    assert fp.rms_m == pytest.approx(np.hypot(0.005, fp.crb_rms_m), rel=1e-9)


def test_too_few_samples_or_a_bad_prior_are_refused_naming_them():
    z = model_samples()
    with pytest.raises(InputError, match="t_plan = 0.005 s leaves 1 samples"):
        bound(T, z, VAR, THETA, PRIOR, 0.005)
    with pytest.raises(InputError, match="prior σ of e_d = 0.0"):
        bound(T, z, VAR, THETA, (0.0, 0.1), 0.15)


def test_the_class_floor_draws_are_seeded_and_match_their_limits():
    """Vanishing covariance: the floor is the median / max of |b| and meets the target iff
    they do; a large covariance makes the target unreachable; the same seed, the same
    figures."""
    tiny = np.eye(2) * 1e-14
    b = [np.array([0.001 * k, 0.0]) for k in range(1, 6)]          # 1..5 mm
    pts = [FloorPoint(0.15, 20, tiny, x) for x in b]
    s = summarize_floor(pts, draws=200)
    assert s.median_m == pytest.approx(0.003, abs=1e-6)
    assert s.worst_m == pytest.approx(0.005, abs=1e-6)
    assert s.target_fraction == 1.0
    far = [replace(p, covariance=np.eye(2) * 1e-4) for p in pts]   # σ = 10 mm per axis
    assert summarize_floor(far, draws=200).target_fraction < 0.01
    assert summarize_floor(far, draws=300, seed=3) == summarize_floor(far, draws=300, seed=3)


def test_the_expected_error_of_the_draws_is_the_bound_s_rms():
    """Over many draws the mean square of |b + ε| is |b|² + tr C_T (checks the draws)."""
    cov = np.array([[4e-6, 1e-6], [1e-6, 2e-6]])
    fp = FloorPoint(0.15, 20, cov, np.array([0.002, -0.001]))
    rng = np.random.default_rng(1)
    e = fp.model_error + rng.multivariate_normal(np.zeros(2), cov, size=200_000)
    assert np.mean(np.sum(e * e, axis=1)) == pytest.approx(fp.rms_m ** 2, rel=0.01)

