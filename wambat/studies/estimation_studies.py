"""Statistical studies of the estimator behind `wambat plot process-noise` and `real-flights`.

- `process_noise_study`: what the process-noise option changes, with and without a wrong e_d,
  against the online-coefficient filter (synthetic flights);
- `real_flight_study`: the estimator on the measured ping-pong flights of
  tests/data/real-ball-flights (via `wambat.prediction.flight_data`).
Results are plain dicts of measured numbers (docs/estimation.md quotes them).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from wambat.estimation.ekf import FrameStatus
from wambat.estimation.hybrid import HybridEstimator, HybridSettings
from wambat.sim.synthetic import synthetic_flight

__all__ = ["process_noise_study", "real_flight_study"]


def process_noise_study(qs=(0.0, 0.01, 0.1, 1.0), e_d_scales=(1.0, 0.7, 1.3),
                        n_flights: int = 60, frame: int = 47, seed: int = 42,
                        online: bool = True) -> dict:
    """What the process-noise option changes: for each filter e_d = scale × true e_d (model
    mismatch when scale ≠ 1) and q [m²/s³], over `n_flights` flights (the three objects in
    turn, constant spin): mean 4-D NEES of (p, v) at `frame` (4 when consistent), median and
    95th percentile of |v error| there [cm/s], median |position error| 0.1 s later [mm] and the
    mean 2-D NEES of that prediction (2 when consistent), and the resets (lost tracks).
    online: add, per scale, a row with q = 0 and e_d, e_m estimated online (augmented EKF,
    prior e_d = scale × true ± 0.05, e_m = true ± 0.005), marked "online": true."""
    from wambat.estimation.ekf import EKFSettings
    from wambat.studies.online_coefficients import TABLE2

    names = list(TABLE2)
    horizon = 14  # frames ≈ 0.1 s at 142 fps
    rows = []
    for scale in e_d_scales:
        for q in list(qs) + (["online"] if online else []):
            rng = np.random.default_rng(seed)
            nees, verr, perr, pnees, resets = [], [], [], [], 0
            for i in range(n_flights):
                name = names[i % 3]
                e_d, e_m = TABLE2[name]
                fl = synthetic_flight(rng, e_d, e_m, object_name=name, n_frames=frame + horizon,
                                      spin_decay=None)
                aug = q == "online"
                ekf = EKFSettings(e_d=scale * e_d, e_m=e_m, process_noise=0.0 if aug else q,
                                  estimate_coefficients=aug,
                                  coefficient_prior=(scale * e_d, 0.05, e_m, 0.005))
                est = HybridEstimator(HybridSettings(ekf=ekf, track_spin=name != "pingpong"))
                for k in range(frame):
                    e = est.update(fl.t[k], fl.z[k], fl.angle[k])
                resets += e.counters.resets
                if not e.initialized:
                    continue
                d = np.concatenate([e.position - fl.p[frame - 1], e.velocity - fl.v[frame - 1]])
                nees.append(d @ np.linalg.solve(e.covariance, d))
                verr.append(np.linalg.norm(d[2:]))
                pr = est.predict(fl.t[frame - 1 + horizon])
                dp = pr.position - fl.p[frame - 1 + horizon]
                perr.append(np.linalg.norm(dp))
                pnees.append(dp @ np.linalg.solve(pr.covariance[:2, :2], dp))
            rows.append({"e_d_scale": scale, "q": 0.0 if q == "online" else q,
                         "online": q == "online", "nees_pv": float(np.mean(nees)),
                         "v_error_cm_s_median": float(np.median(verr) * 100),
                         "v_error_cm_s_p95": float(np.percentile(verr, 95) * 100),
                         "prediction_0p1s_error_mm_median": float(np.median(perr) * 1e3),
                         "prediction_nees_p": float(np.mean(pnees)), "resets": int(resets)})
    return {"frame": frame, "flights": n_flights, "rows": rows}


def real_flight_study(prediction_frames=(30, 60), horizon: float = 0.1,
                      measurement_noise: float = 1.11e-5, directory=None) -> dict:
    """The estimator on the measured ping-pong flights (tests/data/real-ball-flights, ~179 Hz,
    via `wambat.prediction.flight_data`): no angles, so ω_o is unknown.

    Two filters per flight: "table2" (the paper's: fixed e_d = 0.1064, e_m ω = 0) and "online"
    (e_d and the product e_m·ω estimated in the augmented state, ω input 1, prior e_d = 0.1064
    ± 0.05, e_m·ω = 0 ± 0.05). Per flight class: mean NIS, gated frames, resets, and for a
    prediction `horizon` s ahead from each frame of `prediction_frames`, the median distance to
    the measured position there [mm] and the mean 2-D NEES (with R added; 2 when consistent).
    """
    from wambat.estimation.ekf import EKFSettings
    from wambat.prediction.flight_data import DEFAULT_FLIGHT_DIR, load_flight_classes

    variants = {
        "table2": HybridSettings(ekf=EKFSettings(e_d=0.1064, e_m=0.0,
                                                 measurement_noise=measurement_noise),
                                 track_spin=False),
        "online": HybridSettings(ekf=EKFSettings(e_d=0.1064, e_m=0.0,
                                                 measurement_noise=measurement_noise,
                                                 estimate_coefficients=True,
                                                 coefficient_prior=(0.1064, 0.05, 0.0, 0.05)),
                                 track_spin=False, omega_default=1.0),
    }
    R2 = measurement_noise * np.eye(2)
    out: dict[str, Any] = {"measurement_noise_m2": measurement_noise, "horizon_s": horizon,
                           "classes": {}}
    for fc in load_flight_classes(directory or DEFAULT_FLIGHT_DIR):
        entry: dict[str, Any] = {"flights": len(fc.flights),
                 "frames_per_flight": float(np.mean([f.t.size for f in fc.flights]))}
        for vname, settings in variants.items():
            nis, gated, resets, eds, ks = [], 0, 0, [], []
            perr: dict[int, list[float]] = {k: [] for k in prediction_frames}
            pnees: dict[int, list[float]] = {k: [] for k in prediction_frames}
            for f in fc.flights:
                est = HybridEstimator(settings)
                for k in range(f.t.size):
                    e = est.update(f.t[k], f.positions[k], None)
                    if e.status is FrameStatus.UPDATED and math.isfinite(e.nis):
                        nis.append(e.nis)  # a gated frame's NIS is the refused outlier's
                    j = int(np.searchsorted(f.t, f.t[k] + horizon))
                    if k in perr and j < f.t.size and e.initialized:
                        pr = est.predict(f.t[j])
                        d = pr.position - f.positions[j]
                        perr[k].append(float(np.linalg.norm(d)))
                        pnees[k].append(float(d @ np.linalg.solve(pr.covariance[:2, :2] + R2, d)))
                gated += e.counters.gated
                resets += e.counters.resets
                eds.append(e.e_d)
                ks.append(e.e_m)
            res: dict[str, Any] = {
                   "nis_mean": float(np.mean(nis)), "gated": gated, "resets": resets,
                   "prediction": {str(k): {"n": len(perr[k]),
                                           "error_mm_median": float(np.median(perr[k]) * 1e3)
                                           if perr[k] else None,
                                           "nees_mean": float(np.mean(pnees[k]))
                                           if pnees[k] else None} for k in prediction_frames}}
            if vname == "online":
                res["final_e_d_median"] = float(np.median(eds))
                res["final_e_m_omega_median"] = float(np.median(ks))
            entry[vname] = res
        out["classes"][fc.name] = entry
    return out
