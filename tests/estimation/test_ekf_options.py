"""The flight EKF's options measured on the real flights (issue 17): per-coordinate variance,
Huber weights, random-walk coefficients; and the chain's settings that carry them."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wambat.errors import InputError
from wambat.estimation.ekf import EKFSettings, FlightEKF
from wambat.estimation.real_chain import ChainSettings
from wambat.model.flight import rk4

DT = 1.0 / 179.0
T = np.arange(0, 40) * DT
SIGMA = 1.5e-3


def flight(seed: int = 2) -> np.ndarray:
    rng = np.random.default_rng(seed)
    p, _ = rk4(np.array([0.0, 0.3]), np.array([5.8, 2.1]), 1.0, 0.12, -0.3, T)
    return p + SIGMA * rng.normal(size=p.shape)


def run(settings: EKFSettings, z: np.ndarray, variance=None):
    f = FlightEKF(settings)
    for k in range(T.size):
        st = f.step(T[k], z[k], 1.0, variance)
    return st


def test_a_per_coordinate_variance_weights_each_coordinate():
    """(r, r) is the scalar r bit for bit; a larger r_x widens the x block of P only."""
    z = flight()
    s = EKFSettings(e_d=0.12, e_m=-0.3)
    a, b = run(s, z, SIGMA ** 2), run(s, z, (SIGMA ** 2, SIGMA ** 2))
    assert np.array_equal(a.x, b.x) and np.array_equal(a.P, b.P)
    c = run(s, z, (4 * SIGMA ** 2, SIGMA ** 2))
    assert c.P[0, 0] > 3.5 * a.P[0, 0] and c.P[1, 1] == pytest.approx(a.P[1, 1], rel=0.05)
    with pytest.raises(InputError, match="variance r_y = -1.0"):
        FlightEKF(s).step(0.0, z[0], 1.0, (1e-6, -1.0))


def test_huber_weights_pull_less_on_an_outlier_and_leave_clean_frames_alone():
    """A 6σ sample (inside the χ² gate) moves the state less with Huber weights (k = 2);
    a flight without such samples is nearly unchanged."""
    z = flight()
    s = EKFSettings(e_d=0.12, e_m=-0.3, measurement_noise=SIGMA ** 2)
    h = EKFSettings(e_d=0.12, e_m=-0.3, measurement_noise=SIGMA ** 2, huber_k=2.0)
    ref = run(s, z)
    bad = z.copy()
    bad[-1, 0] += 6 * SIGMA
    plain, robust = run(s, bad), run(h, bad)
    assert abs(robust.x[0] - ref.x[0]) < 0.6 * abs(plain.x[0] - ref.x[0])
    assert np.linalg.norm(run(h, z).x[:2] - ref.x[:2]) < 0.3 * SIGMA


def test_random_walk_coefficients_keep_their_variance_from_collapsing():
    z = flight()
    base = EKFSettings(e_d=0.12, e_m=-0.3, estimate_coefficients=True,
                       coefficient_prior=(0.12, 0.01, -0.3, 0.1))
    walk = EKFSettings(e_d=0.12, e_m=-0.3, estimate_coefficients=True,
                       coefficient_prior=(0.12, 0.01, -0.3, 0.1),
                       coefficient_process_noise=(1e-3, 0.1))
    a, b = run(base, z), run(walk, z)
    assert b.P[4, 4] > a.P[4, 4] and b.P[5, 5] > a.P[5, 5]
    assert b.P[4, 4] < 0.01 ** 2 + T[-1] * 1e-3   # no more than the prior plus the walk


@pytest.mark.parametrize(("make", "needle"), [
    (lambda: EKFSettings(huber_k=0.0), "huber_k = 0.0"),
    (lambda: EKFSettings(huber_k=math.nan), "huber_k = nan"),
    (lambda: EKFSettings(coefficient_process_noise=(-1.0, 0.0)), "coefficient_process_noise"),
    (lambda: ChainSettings(coefficient_prior_scale=0.0), "coefficient_prior_scale"),
    (lambda: ChainSettings(coefficient_random_walk=-1.0), "coefficient_random_walk"),
    (lambda: ChainSettings(huber_k=-2.0), "huber_k"),
])
def test_bad_options_are_refused_naming_them(make, needle):
    with pytest.raises(InputError, match=needle):
        make()
