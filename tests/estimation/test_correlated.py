"""AR(1) measurement noise in the flight EKF (`wambat.estimation.correlated`, issue 17)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wambat.errors import InputError
from wambat.estimation.correlated import (
    PreviousSample,
    differenced,
    leave_one_out_correlation_times,
)
from wambat.estimation.ekf import EKFSettings, FlightEKF, FrameStatus
from wambat.model.flight import rk4

DT = 1.0 / 179.0
T = np.arange(0, 60) * DT
P0, V0, E_D, E_M = np.array([0.0, 0.3]), np.array([5.8, 2.1]), 0.12, -0.3
SIGMA = 1.5e-3  # [m]


def ar1(rng, rho: float, n: int) -> np.ndarray:
    """(n, 2) stationary AR(1) noise of unit variance per coordinate."""
    e = np.empty((n, 2))
    e[0] = rng.normal(size=2)
    for k in range(1, n):
        e[k] = rho * e[k - 1] + math.sqrt(1 - rho * rho) * rng.normal(size=2)
    return e


def test_the_differenced_measurement_s_jacobian_is_its_derivative():
    """H of `differenced` against central differences of h(x) (6-D state with e_d, e_m)."""
    x = np.array([0.1, 0.4, 5.5, 1.8, E_D, E_M])
    prev = PreviousSample(0.0, np.zeros(2), (2e-6, 1e-6))
    args = (DT, np.zeros(2), (3e-6, 1.5e-6), prev, (0.004, 0.003), 1.0, 0.0, 0.0)
    _, h0, H, R = differenced(x, *args)
    num = np.empty((2, 6))
    for i in range(6):
        d = np.zeros(6)
        d[i] = 1e-6
        num[:, i] = (differenced(x + d, *args)[1] - differenced(x - d, *args)[1]) / 2e-6
    assert np.allclose(H, num, rtol=1e-6, atol=1e-10)
    rho = np.exp(-DT / np.array([0.004, 0.003]))
    assert np.allclose(np.diag(R), np.array([3e-6, 1.5e-6]) * (1 - rho ** 2))


def test_white_noise_settings_leave_the_filter_as_it_was():
    """τ = (0, 0) is the plain filter bit for bit."""
    rng = np.random.default_rng(3)
    p, _ = rk4(P0, V0, 1.0, E_D, E_M, T)
    z = p + SIGMA * rng.normal(size=p.shape)
    a = FlightEKF(EKFSettings(e_d=E_D, e_m=E_M, measurement_noise=SIGMA ** 2))
    b = FlightEKF(EKFSettings(e_d=E_D, e_m=E_M, measurement_noise=SIGMA ** 2,
                              noise_correlation_time=(0.0, 0.0)))
    for k in range(T.size):
        sa, sb = a.step(T[k], z[k], 1.0), b.step(T[k], z[k], 1.0)
    assert np.array_equal(sa.x, sb.x) and np.array_equal(sa.P, sb.P)


def test_the_ar1_filter_is_consistent_where_the_white_one_is_over_confident():
    """60 model flights with AR(1) noise (ρ = 0.6 per frame): the 4-D NEES after 30 frames is
    in its 99 % band with the noise's τ given to the filter and far above it without
    (measured 4.41 against 15.1); the mean NIS stays near 2 with it (1.91)."""
    rng = np.random.default_rng(11)
    rho = 0.6
    tau = -DT / math.log(rho)
    nees = {"ar1": [], "white": []}
    nis = []
    for _ in range(60):
        v0 = V0 + rng.normal(scale=0.2, size=2)
        p, v = rk4(P0, v0, 1.0, E_D, E_M, T)
        z = p + SIGMA * ar1(rng, rho, T.size)
        for name, tc in (("ar1", (tau, tau)), ("white", (0.0, 0.0))):
            f = FlightEKF(EKFSettings(e_d=E_D, e_m=E_M, measurement_noise=SIGMA ** 2,
                                      noise_correlation_time=tc))
            for k in range(31):
                st = f.step(T[k], z[k], 1.0)
                if name == "ar1" and st.status is FrameStatus.UPDATED and math.isfinite(st.nis):
                    nis.append(st.nis)
            d = st.x - np.concatenate([p[30], v[30]])
            nees[name].append(float(d @ np.linalg.solve(st.P, d)))
    lo, hi = 3.3, 4.8   # ≈ 99 % band of a mean of 60 χ²₄ draws
    assert lo < np.mean(nees["ar1"]) < hi
    assert np.mean(nees["white"]) > 1.5 * hi
    assert np.mean(nis) == pytest.approx(2.0, abs=0.2)


def test_correlation_times_come_from_the_other_flights_and_recover_rho():
    """On 20 flights of AR(1) residuals (ρ = 0.3 along x, 0 in y) the leave-one-out τ_x
    gives ρ within 0.08 (seed 0: 0.28-0.31; the mean over 8 seeds 0.25-0.36) and ρ_y ≈ 0;
    replacing flight 0's residuals changes flight 0's τ not at all and the others' τ."""
    rng = np.random.default_rng(0)
    times, res = [], []
    for _ in range(20):
        e = ar1(rng, 0.3, 45) * SIGMA
        e[:, 1] = SIGMA * rng.normal(size=45)
        times.append(T[:45].copy())
        res.append(e)
    taus = leave_one_out_correlation_times(times, res)
    rho_x = np.exp(-DT / np.array([t[0] for t in taus]))
    assert np.all(np.abs(rho_x - 0.3) < 0.08)
    assert all(t[1] < DT / math.log(1 / 0.05) for t in taus)   # ρ_y below 0.05 or τ = 0
    res2 = list(res)
    res2[0] = SIGMA * ar1(rng, 0.9, 45)
    taus2 = leave_one_out_correlation_times(times, res2)
    assert taus2[0] == taus[0] and taus2[1] != taus[1]


def test_a_bad_correlation_time_is_refused_naming_it():
    with pytest.raises(InputError, match="noise_correlation_time"):
        EKFSettings(noise_correlation_time=(-0.01, 0.0))
    with pytest.raises(InputError, match="noise_correlation_time"):
        EKFSettings(noise_correlation_time=(0.01,))  # type: ignore[arg-type]
