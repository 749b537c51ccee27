"""Flight part of `wambat bench physics`: predictor throughput and accuracy (issue 3).

- throughput: closed form and RK4 on a batch of 10⁴ start states × 50 times (one call each),
  and the same work by scipy's solve_ivp (DOP853, rtol 1e-10, atol 1e-12, one call per
  trajectory, dense output at the 50 times) on fewer states;
- accuracy: error of each predictor against the reference at 0.3 s and 0.6 s for each object
  of Table 2 over launches at 2-8 m/s, all directions, spins up to ±60 rad/s.
"""

from __future__ import annotations

import functools

import numpy as np

from wambat.bench import timeit_per_call
from wambat.config import OBJECT_NAMES, load_object
from wambat.model.flight import simulate_reference
from wambat.output import Progress
from wambat.prediction import PREDICTORS

__all__ = ["measure"]

BATCH = 10_000  # start states of the throughput runs
N_TIMES = 50  # times per trajectory
HORIZON = 0.8  # [s]
N_IVP = 20  # trajectories integrated one by one by solve_ivp
N_ACCURACY = 500  # launches per object in the accuracy table
ERROR_TIMES = (0.3, 0.6)  # [s]


def _launches(rng: np.random.Generator, n: int):
    """Random start velocities (2-8 m/s, any direction) and spins (|ω| ≤ 60 rad/s)."""
    speed = rng.uniform(2.0, 8.0, n)
    angle = rng.uniform(-np.pi, np.pi, n)
    v0 = np.stack([speed * np.cos(angle), speed * np.sin(angle)], axis=-1)
    return v0, rng.uniform(-60.0, 60.0, n)


def measure(progress_enabled: bool = True, batch: int = BATCH, n_ivp: int = N_IVP) -> dict:
    rng = np.random.default_rng(42)
    obj = load_object("pingpong")
    v0, w = _launches(rng, batch)
    p0 = np.zeros((batch, 2))
    t = np.linspace(0.0, HORIZON, N_TIMES)
    bar = Progress("flight bench", 2 + len(PREDICTORS) + len(OBJECT_NAMES), progress_enabled)
    out: dict = {"object": obj.name, "batch_states": batch, "times_per_state": N_TIMES,
                 "horizon_s": HORIZON, "predictors": {}}
    for name, pred in PREDICTORS.items():
        timing = timeit_per_call(functools.partial(pred.predict, p0, v0, w, obj.e_d, obj.e_m, t),
                                 min_time=1.0)
        out["predictors"][name] = {
            "call_s": timing["best_s"], "call_s_median": timing["median_s"],
            "trajectories_per_s": batch / timing["best_s"],
            "evaluations_per_s": batch * N_TIMES / timing["best_s"]}
        bar.update()
    timing = timeit_per_call(
        lambda: [simulate_reference(p0[i], v0[i], w[i], obj.e_d, obj.e_m, t)
                 for i in range(n_ivp)], min_time=1.0, repeat=3)
    ivp_per_traj = timing["best_s"] / n_ivp
    out["solve_ivp"] = {"states": n_ivp, "per_trajectory_s": ivp_per_traj,
                        "trajectories_per_s": 1.0 / ivp_per_traj,
                        "note": "one solve_ivp call (DOP853, rtol 1e-10, atol 1e-12) per state"}
    bar.update()
    cf = out["predictors"]["closed_form"]["call_s"] / batch
    for row in out["predictors"].values():
        per = row["call_s"] / batch
        row["per_trajectory_s"] = per
        row["speedup_vs_solve_ivp"] = ivp_per_traj / per
        row["cost_vs_closed_form"] = per / cf
    out["accuracy"] = {}
    v_acc, w_acc = _launches(rng, N_ACCURACY)
    for obj_name in OBJECT_NAMES:
        o = load_object(obj_name)
        p_ref, _ = simulate_reference([0.0, 0.0], v_acc, w_acc, o.e_d, o.e_m, ERROR_TIMES)
        rows = {}
        for name, pred in PREDICTORS.items():
            p, _ = pred.predict([0.0, 0.0], v_acc, w_acc, o.e_d, o.e_m, ERROR_TIMES)
            err = np.linalg.norm(p - p_ref, axis=-1)  # (N, 2 times)
            rows[name] = {f"t={tt}s": {"median_m": float(np.median(err[:, j])),
                                       "max_m": float(np.max(err[:, j]))}
                          for j, tt in enumerate(ERROR_TIMES)}
        out["accuracy"][obj_name] = {"e_d": o.e_d, "e_m": o.e_m, "launches": N_ACCURACY,
                                     "errors": rows}
        bar.update()
    out["accuracy_note"] = ("position error against simulate_reference over random launches "
                            "at 2-8 m/s, any direction, |ω| ≤ 60 rad/s, from the same start")
    bar.close()
    return out
