"""Tests of wambat.estimation.spin: the quadratic least-squares fit of the rotation angle
(Section 3.2)."""

import math

import numpy as np
import pytest

from wambat.errors import InputError
from wambat.estimation.spin import (
    SpinTracker,
    constant_rate_filter,
    fit_spin,
    unwrap_angles,
    unwrap_to,
)

DEG = math.pi / 180.0


def wrap(theta):
    return np.angle(np.exp(1j * np.asarray(theta)))


def fig5_pattern(rng, fps, n_frames=99, omega0=12.0, tau=2.5, sigma=1.5 * DEG, theta0=0.3):
    """The dumbbell flight of Fig. 5, synthetic: ω(t) = ω₀ exp(-t/τ), 12 → 9.3 rad/s over 99
    frames (roughly linear drift), angle noise σ (the detector's 1-2°), wrapped to (-π, π]."""
    t = np.arange(n_frames) / fps
    theta = theta0 + omega0 * tau * (1.0 - np.exp(-t / tau))
    omega = omega0 * np.exp(-t / tau)
    return t, theta, omega, wrap(theta + rng.normal(0.0, sigma, n_frames))


def test_exact_quadratic_is_recovered():
    """Noise-free angles of a quadratic: the fit returns its coefficients and derivative."""
    t = np.linspace(0.0, 0.5, 40)
    theta = 0.7 - 11.0 * t + 1.5 * t**2
    fit = fit_spin(t, wrap(theta), sigma=0.01)
    np.testing.assert_allclose(fit.coefficients, [0.7, -11.0, 1.5], atol=1e-9)
    pred = fit.predict(np.array([0.6, 0.8]))
    np.testing.assert_allclose(pred.theta, 0.7 - 11.0 * pred.t + 1.5 * pred.t**2, atol=1e-9)
    np.testing.assert_allclose(pred.omega, -11.0 + 3.0 * pred.t, atol=1e-9)
    assert fit.residual_rms < 1e-10


def test_unwrap_full_turn_and_symmetric_period():
    """Unwrapping undoes wrapping for a full 2π marker and, with period π, for a π-symmetric
    object whose angle is known only modulo π."""
    t = np.arange(80) / 142.0
    theta = 0.2 + 20.0 * t  # 20 rad/s: 0.14 rad per frame
    np.testing.assert_allclose(unwrap_angles(wrap(theta)), theta, atol=1e-12)
    half = np.mod(theta, math.pi)
    np.testing.assert_allclose(unwrap_angles(half, period=math.pi), theta, atol=1e-12)
    assert unwrap_to(0.1, 2 * math.pi + 0.3) == pytest.approx(2 * math.pi + 0.1)


def test_tracker_equals_batch_fit_and_survives_a_gap():
    """The online tracker gives the batch fit's coefficients (to 1e-9) even across 46 missed
    frames during which the object turns by more than π (unwrapped against the prediction)."""
    rng = np.random.default_rng(42)
    t, theta, _, meas = fig5_pattern(rng, 142.0)
    keep = np.ones(t.size, bool)
    keep[40:86] = False  # 46 frames ≈ 0.32 s at ≈ 10.5 rad/s: the object turns > π unseen
    assert theta[86] - theta[39] > math.pi
    tracker = SpinTracker(angle_sigma=1.5 * DEG)
    for ti, mi in zip(t[keep], meas[keep], strict=False):
        assert tracker.add(ti, mi)
    batch = fit_spin(t[keep], theta[keep] + wrap(meas[keep] - theta[keep]), sigma=1.5 * DEG,
                     period=None)
    np.testing.assert_allclose(tracker.fit.coefficients, batch.coefficients, atol=1e-9)
    np.testing.assert_allclose(tracker.fit.covariance, batch.covariance, rtol=1e-9)
    assert tracker.n == keep.sum() and tracker.n_rejected == 0


@pytest.mark.parametrize("fps", [142.0, 150.0])
def test_fig5_prediction_a_tenth_of_a_second_ahead(fps):
    """Fig. 5 pattern, 200 seeds: the fit over the first 45 frames predicts ω 0.1 s after the
    45th frame within 1 rad/s in every flight (measured max 0.81 / 0.87 rad/s at 142 / 150 fps,
    p95 ≈ 0.55, at 1.5° noise); over 86 frames within 0.5 rad/s (max 0.33). Its σ covers the
    error: ≥ 90 % of flights within 2σ."""
    rng = np.random.default_rng(42)
    err = {45: [], 86: []}
    within = []
    for _ in range(200):
        t, _, _, meas = fig5_pattern(rng, fps)
        for n in (45, 86):
            fit = fit_spin(t[:n], meas[:n], sigma=1.5 * DEG)
            t_star = t[n - 1] + 0.1
            pred = fit.predict(t_star)
            e = float(pred.omega) - 12.0 * math.exp(-t_star / 2.5)
            err[n].append(abs(e))
            if n == 45:
                within.append(abs(e) <= 2.0 * float(pred.omega_sigma))
    assert max(err[45]) < 1.0
    assert np.percentile(err[45], 95) < 0.7
    assert max(err[86]) < 0.5
    assert np.mean(within) >= 0.90


def test_covariance_matches_the_spread_over_seeds():
    """For exactly quadratic angles, the fit's σ of ω at the last frame matches the empirical
    standard deviation over 400 seeds within 10 %."""
    rng = np.random.default_rng(42)
    t = np.arange(60) / 142.0
    theta = 1.0 + 10.0 * t - 2.0 * t**2
    omegas = []
    for _ in range(400):
        fit = fit_spin(t, theta + rng.normal(0.0, 2 * DEG, t.size), sigma=2 * DEG, period=None)
        omegas.append(float(fit.predict(t[-1]).omega))
    sigma = float(fit.predict(t[-1]).omega_sigma)
    assert np.std(omegas) == pytest.approx(sigma, rel=0.10)


def test_tracker_gates_an_outlier_and_refuses_nan():
    """A 40° outlier after the gate is armed is refused and counted; NaN is refused uncounted;
    the fit is then the same as without them."""
    rng = np.random.default_rng(42)
    t, _, _, meas = fig5_pattern(rng, 142.0, n_frames=40)
    clean, dirty = SpinTracker(), SpinTracker()
    for k, (ti, mi) in enumerate(zip(t, meas, strict=False)):
        clean.add(ti, mi)
        if k == 20:
            assert not dirty.add(ti, mi + 40 * DEG)
        elif k == 25:
            assert not dirty.add(ti, math.nan)
        else:
            assert dirty.add(ti, mi)
    assert dirty.n_rejected == 1 and dirty.n == clean.n - 2
    assert abs(float(dirty.fit.predict(t[-1]).omega) - float(clean.fit.predict(t[-1]).omega)) < 0.2


def test_bad_input_messages():
    with pytest.raises(InputError, match="needs at least 3"):
        fit_spin([0.0, 0.1], [0.0, 1.0])
    with pytest.raises(InputError, match="strictly increasing"):
        fit_spin([0.0, 0.1, 0.1], [0.0, 1.0, 2.0])
    with pytest.raises(InputError, match="sigma = -1.0 must be > 0"):
        fit_spin([0.0, 0.1, 0.2], [0.0, 1.0, 2.0], sigma=-1.0)
    with pytest.raises(InputError, match="theta = .* must be finite"):
        fit_spin([0.0, 0.1, 0.2], [0.0, math.nan, 2.0])


def test_constant_rate_filter_lags_a_drifting_spin():
    """Section 3.2: the filter with dω/dt = 0 'barely updates' — on the Fig. 5 pattern its ω at
    frame 86 is off by more than the quadratic fit's (median over 50 seeds, ≥ 3× larger), and
    on a truly constant ω it is accurate (< 0.2 rad/s)."""
    rng = np.random.default_rng(42)
    kf_err, fit_err = [], []
    for _ in range(50):
        t, theta, omega, meas = fig5_pattern(rng, 142.0)
        cont = unwrap_angles(meas)
        _, w_kf, _ = constant_rate_filter(t[:86], cont[:86], 1.5 * DEG)
        kf_err.append(abs(w_kf[-1] - omega[85]))
        fit_err.append(abs(fit_spin(t[:86], meas[:86], sigma=1.5 * DEG).at(t[85])[1] - omega[85]))
    assert np.median(kf_err) > 3.0 * np.median(fit_err)
    t = np.arange(86) / 142.0
    _, w_kf, _ = constant_rate_filter(t, 0.3 + 10.0 * t + rng.normal(0, 1.5 * DEG, 86), 1.5 * DEG)
    assert abs(w_kf[-1] - 10.0) < 0.2
