"""Per-frame cost of the estimation path, for `wambat bench vision` (which calls `measure`).

Measures, on synthetic dumbbell flights at 142 fps and the paper's noise (wambat.estimation.
synthetic): the flight EKF's predict + update per frame (`FlightEKF.step`), the hybrid
estimator's per-frame `update` (EKF + spin fit + convergence test), its `predict(t*)` 0.1 s
ahead, and the two parts of an EKF step (RK4 propagation over one frame, filterpy's update).
Per-frame figures are timed call by call with `time.perf_counter` over every post-initial frame
of the flights; the parts with `wambat.bench.timeit_per_call`.
"""

from __future__ import annotations

import time

import numpy as np
from filterpy.kalman import ExtendedKalmanFilter

from wambat.bench import timeit_per_call
from wambat.estimation import (
    EKFSettings,
    FlightEKF,
    FrameStatus,
    HybridEstimator,
    HybridSettings,
    propagate,
)
from wambat.output import Progress
from wambat.sim.synthetic import synthetic_flight

__all__ = ["measure"]

E_D, E_M = 0.0738, 0.0016  # Table 2 dumbbell
N_FLIGHTS = 20
N_FRAMES = 85


def _stats(samples: list[float]) -> dict:
    a = np.asarray(samples)
    return {"median_us": float(np.median(a) * 1e6), "p99_us": float(np.percentile(a, 99) * 1e6),
            "mean_us": float(a.mean() * 1e6), "frames": int(a.size)}


def measure(progress_enabled: bool = True) -> dict:
    """Timing figures of the estimation path (see the module docstring), in µs."""
    rng = np.random.default_rng(42)
    flights = [synthetic_flight(rng, E_D, E_M, n_frames=N_FRAMES) for _ in range(N_FLIGHTS)]
    settings = HybridSettings(ekf=EKFSettings(e_d=E_D, e_m=E_M))
    ekf_times, hyb_times, pred_times = [], [], []
    bar = Progress("estimation timing", 2 * N_FLIGHTS, progress_enabled)
    for fl in flights:
        ekf = FlightEKF(settings.ekf)
        for k in range(N_FRAMES):
            t0 = time.perf_counter()
            st = ekf.step(fl.t[k], fl.z[k], fl.omega[k])
            dt = time.perf_counter() - t0
            if k >= settings.ekf.init_frames and st.status is FrameStatus.UPDATED:
                ekf_times.append(dt)
        bar.update()
    for fl in flights:
        est = HybridEstimator(settings)
        for k in range(N_FRAMES):
            t0 = time.perf_counter()
            e = est.update(fl.t[k], fl.z[k], fl.angle[k])
            dt = time.perf_counter() - t0
            if k >= settings.ekf.init_frames and e.status is FrameStatus.UPDATED:
                hyb_times.append(dt)
            if k >= settings.ekf.init_frames and k % 10 == 0:
                t0 = time.perf_counter()
                est.predict(fl.t[k] + 0.1)
                pred_times.append(time.perf_counter() - t0)
        bar.update()
    bar.close()
    fl = flights[0]
    ekf = FlightEKF(settings.ekf)
    for k in range(30):
        ekf.step(fl.t[k], fl.z[k], fl.omega[k])
    x, P, frame = ekf.x, ekf.P, 1.0 / 142.0
    assert x is not None and P is not None      # after 30 frames the filter has a state
    prop = timeit_per_call(lambda: propagate(x, P, frame, 10.0, E_D, E_M))
    kf = ExtendedKalmanFilter(dim_x=4, dim_z=2)   # the same filterpy call as in FlightEKF
    kf.x, kf.P, kf.R = x, P, np.eye(2) * settings.ekf.measurement_noise
    z = fl.z[30]

    def update():
        kf.x, kf.P = x, P
        kf.update(z, _h, _hx)

    upd = timeit_per_call(update)
    return {
        "setup": {"object": "dumbbell", "fps": 142.0, "flights": N_FLIGHTS, "frames": N_FRAMES,
                  "measurement_noise_m2": settings.ekf.measurement_noise,
                  "rk4_max_step_s": settings.ekf.max_step},
        "ekf_step_per_frame": _stats(ekf_times),
        "hybrid_update_per_frame": _stats(hyb_times),
        "hybrid_predict_0p1s": _stats(pred_times),
        "parts": {"rk4_propagation_one_frame_us": prop["median_s"] * 1e6,
                  "filterpy_update_us": upd["median_s"] * 1e6},
    }


def _h(x):
    H = np.zeros((2, x.shape[0]))
    H[0, 0] = H[1, 1] = 1.0
    return H


def _hx(x):
    return x[:2]
