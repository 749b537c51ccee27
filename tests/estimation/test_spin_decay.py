"""The spin's decay rate λ estimated online from the angles (spin.estimate_decay, hybrid).

Synthetic flights: angles θ(t) = θ0 + ω0 (1 − e^{−λt}) / λ at 142 fps with 1.5° noise,
known modulo 2π (the camera's measurement), with and without decay.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import chi2

from wambat.estimation import HybridEstimator, HybridSettings
from wambat.estimation.spin import DECAY_PRIOR_SIGMA, SpinTracker, estimate_decay, fit_spin

SIGMA = math.radians(1.5)
FPS = 142.0
RUNS = 80


def _angles(rng, rate, duration, omega=None):
    t = np.arange(0.0, duration, 1.0 / FPS)
    w0 = omega if omega is not None else rng.uniform(8.0, 15.0) * rng.choice([-1.0, 1.0])
    th0 = rng.uniform(0.0, 2 * math.pi)
    growth = t if rate == 0.0 else -np.expm1(-rate * t) / rate
    return t, th0 + w0 * growth + rng.normal(0.0, SIGMA, t.size)


def _tracked(t, theta):
    tracker = SpinTracker(angle_sigma=SIGMA)
    for ti, a in zip(t, theta, strict=True):
        tracker.add(float(ti), float(a) % (2 * math.pi))
    return tracker.decay()


@pytest.mark.parametrize("rate", [0.0, 0.4, 1.0])
def test_decay_rate_error_and_nees(rate):
    """After 0.3 s of angles: λ's error is unbiased within its spread and the NEES of the
    posterior (and of the measurement alone) lies in χ²'s 99 % band for RUNS flights."""
    rng = np.random.default_rng(14 + int(10 * rate))
    est = [_tracked(*_angles(rng, rate, 0.3)) for _ in range(RUNS)]
    err = np.array([d.mean - rate for d in est])
    sig = np.array([d.sigma for d in est])
    nees = np.mean((err / sig) ** 2)
    nees_meas = np.mean([((d.measured - rate) / d.measured_sigma) ** 2 for d in est])
    lo, hi = chi2.ppf([0.005, 0.995], RUNS) / RUNS
    assert lo < nees < hi and lo < nees_meas < hi
    assert abs(err.mean()) < 3.0 * sig.mean() / math.sqrt(RUNS) + 0.02   # + prior's pull
    assert 0.05 < sig.mean() < 0.2              # 0.3 s of angles resolve λ to ~0.1 1/s
    rates = np.array([d.rate for d in est])
    means = np.array([d.mean for d in est])
    assert np.all(rates >= 0.0) and np.all(rates == np.maximum(0.0, means))


def test_longer_flights_know_the_rate_better():
    rng = np.random.default_rng(5)
    rms = [math.sqrt(np.mean([(_tracked(*_angles(rng, 0.4, T)).rate - 0.4) ** 2
                              for _ in range(40)])) for T in (0.15, 0.3, 0.5)]
    assert rms[0] > rms[1] > rms[2]
    assert rms[2] < 0.06


def test_slow_spin_leaves_the_prior():
    """A spin too slow to show its decay: the posterior is the prior N(0, σ_p²)."""
    rng = np.random.default_rng(2)
    d = _tracked(*_angles(rng, 0.4, 0.3, omega=1e-3))
    assert d.sigma == pytest.approx(DECAY_PRIOR_SIGMA, rel=1e-3)
    assert abs(d.mean) < 0.05


def test_estimate_decay_matches_an_exact_quadratic():
    """Noise-free θ = c0 + c1 τ + c2 τ²: λ = −2 c2 / ω(t_m) at the span's middle."""
    t = np.linspace(0.0, 0.4, 57)
    c1, c2 = 12.0, -2.4
    fit = fit_spin(t, 0.5 + c1 * t + c2 * t * t, sigma=SIGMA, period=None)
    d = estimate_decay(fit, 0.0, 0.4, prior_sigma=1e6)   # prior negligible
    assert d.measured == pytest.approx(-2 * c2 / (c1 + 2 * c2 * 0.2), rel=1e-9)
    assert d.mean == pytest.approx(d.measured, rel=1e-6)
    with pytest.raises(Exception, match="prior_sigma"):
        estimate_decay(fit, 0.0, 0.4, prior_sigma=0.0)


def _run_hybrid(settings, rate, rng):
    est = HybridEstimator(settings)
    t, theta = _angles(rng, rate, 0.3)
    p0, v0 = np.array([3.9, 0.4]), np.array([-5.0, 3.0])
    out = None
    for ti, a in zip(t, theta, strict=True):
        pos = p0 + v0 * ti + np.array([0.0, -4.9 * ti * ti])
        out = est.update(float(ti), pos, float(a) % (2 * math.pi))
    return out


def test_hybrid_estimate_carries_the_rate():
    on = _run_hybrid(HybridSettings.from_config("dumbbell"), 0.8, np.random.default_rng(7))
    off = _run_hybrid(HybridSettings.from_config("dumbbell", estimate_decay=False), 0.8,
                      np.random.default_rng(7))
    ball = _run_hybrid(HybridSettings.from_config("pingpong"), 0.8, np.random.default_rng(7))
    assert on.decay_rate == pytest.approx(0.8, abs=4 * on.decay_rate_sigma)
    assert 0.0 < on.decay_rate_sigma < 0.3
    assert off.decay_rate == 0.0 and math.isnan(off.decay_rate_sigma)
    assert ball.decay_rate == 0.0                         # the ball's spin is untracked
    assert (on.theta, on.omega) == (off.theta, off.omega)  # the fit itself is unchanged
