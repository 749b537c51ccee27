"""Tests of wambat.prediction.fitting: the Appendix G least squares (105) and the nonlinear fit
of start
states and coefficients, including the reported uncertainty under R = 1.11e-5 m²."""

from __future__ import annotations

import numpy as np
import pytest

from wambat.config import OBJECT_NAMES, load_object
from wambat.errors import InputError
from wambat.model.flight import closed_form, gravity_only, simulate_reference
from wambat.prediction.fitting import (
    PAPER_NOISE_VARIANCE,
    Throw,
    closed_form_basis,
    fit_coefficients,
    fit_flights,
)

FPS = 142.0  # camera frame rate (config/camera.toml)
LAUNCHES = [((4.0, 3.0), 20.0), ((5.0, 1.0), -30.0), ((3.0, 4.0), 40.0)]


def throws(e_d, e_m, n=60, noise=0.0, rng=None, launches=LAUNCHES):
    """Synthetic throws from the reference integration, optionally with Gaussian noise."""
    t = np.arange(n) / FPS
    out = []
    for v0, w in launches:
        p, _ = simulate_reference([0.0, 1.0], v0, w, e_d, e_m, t)
        if noise:
            p = p + rng.normal(0.0, np.sqrt(noise), p.shape)
        out.append(Throw(t + 0.3, p, v0=v0, omega=w))  # t need not start at 0
    return out


def test_basis_makes_the_closed_form_affine_in_the_coefficients():
    """p = p̃ + M(t)(e_d, e_m)ᵀ (eq. 104) reproduces (85) for any coefficients."""
    rng = np.random.default_rng(42)
    v0, w = rng.uniform(-8, 8, (5, 2)), rng.uniform(-60, 60, 5)
    t = np.linspace(0, 0.8, 11)
    M = closed_form_basis(v0, w, t)
    for e_d, e_m in [(0.1064, 0.0149), (0.03, -0.002)]:
        p, _ = closed_form([0.0, 0.0], v0, w, e_d, e_m, t)
        pg, _ = gravity_only([0.0, 0.0], v0, w, 0.0, 0.0, t)
        assert np.max(np.abs(pg + M @ np.array([e_d, e_m]) - p)) < 1e-12


@pytest.mark.parametrize("obj", OBJECT_NAMES)
def test_accurate_fit_recovers_coefficients_from_noise_free_throws(obj):
    """(105) solved on the accurate model recovers e_d, e_m within 2 % (measured: ~1e-8) from
    noise-free reference throws, one throw alone and three together."""
    e_d, e_m = load_object(obj).e_d, load_object(obj).e_m
    th = throws(e_d, e_m)
    for subset in (th[:1], th):
        fit = fit_coefficients(subset, model="rk4")
        assert fit.e_d == pytest.approx(e_d, rel=1e-6)
        assert fit.e_m == pytest.approx(e_m, rel=1e-4)
        assert fit.residual_rms < 1e-8 and fit.n_samples == 60 * len(subset)


def test_paper_fit_recovers_coefficients_on_short_segments_and_is_biased_on_long_ones():
    """The paper's (105) on the closed form recovers e_d, e_m within 2 % over 10 frames (70 ms),
    but inherits the closed form's bias over 60 frames (measured: -6 % e_d, -11 % e_m)."""
    e_d, e_m = load_object("pingpong").e_d, load_object("pingpong").e_m
    short = fit_coefficients(throws(e_d, e_m, n=10))
    assert short.e_d == pytest.approx(e_d, rel=0.02) and short.e_m == pytest.approx(e_m, rel=0.02)
    long = fit_coefficients(throws(e_d, e_m, n=60))
    assert -0.08 < long.e_d / e_d - 1 < -0.04 and -0.14 < long.e_m / e_m - 1 < -0.08


@pytest.mark.parametrize("model", ["rk4", "closed_form"])
def test_reported_sigma_matches_monte_carlo(model):
    """σ(e_d), σ(e_m) under R = 1.11e-5 m² agree with the spread of 150 seeded noisy fits within
    a factor 1.5 (the covariance includes the noise of p̄₀ shared by every Δp_i)."""
    rng = np.random.default_rng(42)
    e_d, e_m = 0.1064, 0.0149
    clean = throws(e_d, e_m)
    fit = fit_coefficients(clean, model=model)
    est = np.array([[f.e_d, f.e_m] for f in (
        fit_coefficients(throws(e_d, e_m, noise=PAPER_NOISE_VARIANCE, rng=rng), model=model)
        for _ in range(150))])
    spread = est.std(axis=0)
    assert 1 / 1.5 < fit.sigma_e_d / spread[0] < 1.5
    assert 1 / 1.5 < fit.sigma_e_m / spread[1] < 1.5
    assert fit.covariance[0, 0] == pytest.approx(fit.sigma_e_d**2)


def test_known_start_position_gives_r_times_inverse_normal_matrix():
    th = [Throw(x.t, x.positions, v0=x.v0, omega=x.omega, p0=x.positions[0]) for x in
          throws(0.1, 0.01)]
    fit = fit_coefficients(th, model="closed_form")
    A = sum(np.einsum("ncj,nck->jk", M, M) for M in
            (closed_form_basis(x.v0, x.omega, x.t - x.t[0]) for x in th))
    assert np.allclose(fit.covariance, PAPER_NOISE_VARIANCE * np.linalg.inv(A), rtol=1e-10)


def test_nonlinear_fit_recovers_state_and_coefficients():
    """From positions only (no v⁽⁰⁾), one flight: p0, v0, e_d, k = e_m ω exact to 1e-6."""
    (th,) = throws(0.1064, 0.0149, launches=LAUNCHES[:1])
    fit = fit_flights([Throw(th.t, th.positions)])
    assert fit.success
    assert fit.e_d == pytest.approx(0.1064, rel=1e-6)
    assert fit.k == pytest.approx(0.0149 * 20.0, rel=1e-5)
    assert np.allclose(fit.p0[0], [0.0, 1.0], atol=1e-8)
    assert np.allclose(fit.v0[0], [4.0, 3.0], atol=1e-7)
    assert fit.residual_rms[0] < 1e-8


def test_nonlinear_fit_shares_coefficients_over_flights():
    """Three flights, shared e_d and e_m with known spins (spin_known): recovered to 1e-6."""
    fit = fit_flights([Throw(x.t, x.positions, omega=x.omega) for x in throws(0.0738, 0.0016)],
                      spin_known=True)
    assert fit.e_d == pytest.approx(0.0738, rel=1e-6) and fit.k == pytest.approx(0.0016, rel=1e-5)
    assert fit.p0.shape == (3, 2) and fit.covariance.shape == (14, 14)


def test_nonlinear_fit_sigma_matches_monte_carlo():
    """σ(e_d), σ(k) of the nonlinear fit (R (JᵀJ)⁻¹) vs the spread of 40 seeded noisy fits."""
    rng = np.random.default_rng(42)
    launch = LAUNCHES[:1]
    (clean,) = throws(0.1064, 0.0149, launches=launch)
    fit = fit_flights([Throw(clean.t, clean.positions)])
    est = []
    for _ in range(40):
        (th,) = throws(0.1064, 0.0149, noise=PAPER_NOISE_VARIANCE, rng=rng, launches=launch)
        f = fit_flights([Throw(th.t, th.positions)])
        est.append([f.e_d, f.k])
    spread = np.std(est, axis=0)
    assert 1 / 1.5 < fit.sigma_e_d / spread[0] < 1.5
    assert 1 / 1.5 < fit.sigma_k / spread[1] < 1.5


def test_bad_inputs_raise_input_error_naming_the_value():
    t = np.arange(5) / FPS
    with pytest.raises(InputError, match=r"t = \[0.028169.* must be strictly increasing"):
        Throw(t[::-1], np.zeros((5, 2)))
    with pytest.raises(InputError, match=r"positions has shape \(5, 3\)"):
        Throw(t, np.zeros((5, 3)))
    with pytest.raises(InputError, match=r"throws\[0\]\.v0 = None"):
        fit_coefficients(Throw(t, np.zeros((5, 2))))
    with pytest.raises(InputError, match=r"model = 'euler' is not one of"):
        fit_coefficients(Throw(t, np.zeros((5, 2)), v0=[1, 1]), model="euler")
    with pytest.raises(InputError, match=r"e_m cannot be fitted when omega = 0"):
        fit_coefficients(throws(0.1, 0.0, launches=[((4.0, 3.0), 0.0)]))
    with pytest.raises(InputError, match=r"noise_variance = -1.0 must be >= 0"):
        fit_coefficients(throws(0.1, 0.01), noise_variance=-1.0)
    with pytest.raises(InputError, match=r"flights = \[\] must hold at least one flight"):
        fit_flights([])
