"""The batch (MAP least-squares) chain against the EKF chain (issue 17 variants).

With q = 0 and a diffuse start the EKF solves the same least-squares problem recursively, so
on flights of the model itself (seeded, 1 mm noise) the two give the same median error to
within 1 mm (measured: 0.001 mm at 0.10 s, 0.43 mm at 0.15 s, the EKF's linearization in the
coefficients); both come close to the truth; a bad option is refused by name.
"""

from __future__ import annotations

import numpy as np
import pytest

from wambat.errors import InputError
from wambat.estimation.real_chain import ChainFlight, ChainSettings, run_chain
from wambat.model.flight import rk4_trajectory
from wambat.studies.chain_batch import BatchSettings, batch_chain

E_D, K = 0.11, -0.2   # a no-spin ping-pong ball's class values (measured flights: 0.109, -0.19)
FPS = 180.0


def _flights(n=4, seed=7):
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, 0.42, 1 / FPS)
    out = []
    for i in range(n):
        e_d, k = E_D + 0.003 * rng.normal(), K + 0.01 * rng.normal()
        traj = rk4_trajectory([0.0, 0.3 + 0.01 * rng.normal()],
                              [4.8 + 0.05 * rng.normal(), 1.6 + 0.1 * rng.normal()],
                              1.0, e_d, k, t[-1], max_step=0.002)
        z = traj(t)[0] + rng.normal(0.0, 1e-3, (t.size, 2))
        out.append(ChainFlight(f"f{i}", t, z, E_D, K, traj, 0.003, 0.01, e_d, k))
    return out


def test_the_batch_fit_and_the_ekf_agree_on_model_flights():
    flights = _flights()
    s = ChainSettings(plan_times=(0.10, 0.15), residual_template=False)
    ekf = run_chain(flights, s)[0]
    for noise, ar1 in (("isotropic", False), ("per_coordinate", True)):
        batch = batch_chain(flights, s, BatchSettings(noise=noise, ar1=ar1))
        for a, b in zip(ekf, batch, strict=True):
            assert abs(a.median_error_m - b.median_error_m) < 1e-3  # measured 0.001, 0.43 mm
            assert b.worst_error_m < 0.02 and b.lost_tracks == 0
            assert 1.0 < b.mean_nis < 3.0  # whitened χ² per sample near 2


@pytest.mark.parametrize("changes, needle", [({"noise": "white"}, "noise = 'white'"),
                                             ({"launch_prior": -1.0}, "launch_prior = -1.0")])
def test_bad_batch_settings_are_refused_naming_the_value(changes, needle):
    with pytest.raises(InputError, match=needle):
        BatchSettings(**changes)
