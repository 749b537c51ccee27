"""Measurements of the MPC, torque check and ready motion (merged by `wambat bench trajectory`).

`measure(progress_enabled) -> dict`:

- `mpc.warm_replan_target`: the figure for issue 4's target "an MPC warm re-solve under
  2 ms", both ways, each with its verdict: OSQP's own time (update + solve) and the whole
  `ArmMpc.plan` call (OSQP plus the Python around it: bounds, warm start, exact rebuild,
  exact segment and torque checks), median and p90 of the warm re-plans, with the terminal
  state unchanged and with terminal noise, each without and with the torque rows, and the
  noisy re-plans from τ = 0.6 s, the longest horizon (from the `replan` runs below; each
  also gives the `ArmMpc` setup time of all horizon buckets and the whole-call time of the
  cycles that changed bucket);
- `mpc`: the two-joint swing QP (`ArmMpc`, knots every 2 ms) cold (fresh problem) and warm
  (replanning every camera frame, 7 ms, from the state on the previous plan, with and
  without noise on the terminal state): OSQP iterations and times (median, 90th percentile,
  max), wall time per cycle; the same with the torque rows (WAM limits, and J2's limit at
  80 % of the free swing's peak); the noisy re-plans with OSQP's time limit at 2 ms (the
  fallback), and over 5 seeds (solved and other cycles apart); per run how each warm
  cycle's OSQP was started (`warm_starts`: at the exact optimum or why not) and how many
  ran the problem without torque rows (`warm_solves_without_torque_rows`); the torque
  linearization time (Jacobians at every knot and every 10th); re-planning figures for
  knots every 2, 10 and 20 ms;
- `torque_check`: one swing checked every 0.5 ms, closed form and Pinocchio RNEA;
- `ready_motion`: toppra under velocity, acceleration and torque limits, and its dense check;
- `reachable_area`: area of the reachable (φ_k, ω_k) set at t* for the MPC and the quartic
  over a grid of φ_k, and their ratio, for three start states per joint.
"""

from __future__ import annotations

import dataclasses
import functools
import time
from typing import Any

import numpy as np

from wambat.bench import timeit_per_call
from wambat.model.arm import load_arm
from wambat.output import Progress
from wambat.trajectory.base import StartState
from wambat.trajectory.mpc.active_set import OUTCOMES
from wambat.trajectory.mpc.generator import ArmMpc, MpcGenerator, SwingQPSettings
from wambat.trajectory.ready import ready_motion
from wambat.trajectory.torque import check_torque

__all__ = ["grid_figures", "measure", "warm_replan"]

FRAME = 1.0 / 142.0        # [s] camera period (about 7 ms)
TARGET_WARM_S = 2e-3       # issue 4: "an MPC warm re-solve under 2 ms"
TAU = 0.4                  # [s] remaining swing at the first plan
LONG_TAU = 0.6             # [s] the same from the MPC's longest horizon (max_horizon)
START = np.array([[0.5, 0.0, 0.0], [1.0, 0.0, 0.0]])
TERMINAL = np.array([[0.8, 0.5], [1.5, 2.0]])
TORQUE_START = np.array([[0.4, 0.0, 0.0], [0.8, 0.0, 0.0]])
TORQUE_TERMINAL = np.array([[0.6, 1.0], [2.2, 4.0]])
REST, READY = np.array([1.5, 0.0]), np.array([0.3, 2.0])
REACH_TAU = 0.3            # [s]
REACH_POINTS = 41          # φ_k grid per start state
REACH_STARTS = {           # joint index -> three (φ_a, ω_a, ψ_a)
    0: [(0.5, 0.0, 0.0), (1.5, 0.8, 0.0), (0.2, -0.5, 2.0)],
    1: [(1.0, 0.0, 0.0), (2.0, 2.0, 0.0), (0.0, -3.0, 20.0)],
}


def _stats(values: list[float]) -> dict:
    arr = np.asarray(values, dtype=float)
    if arr.size == 0:
        return {"median": None, "p90": None, "max": None, "n": 0}
    return {"median": float(np.median(arr)), "p90": float(np.percentile(arr, 90)),
            "max": float(np.max(arr)), "n": int(arr.size)}


def _replan(arm, start, terminal, tau, cycles: int, noise: float, limits=None,
            torque_limits: bool = False, seed: int = 42,
            settings: SwingQPSettings | None = None, warm_time_limit: float = 0.0) -> dict:
    """Plan once cold, then `cycles` warm re-plans one frame apart (with OSQP's time budget
    `warm_time_limit` [s] per solve if > 0); per-cycle figures."""
    rng = np.random.default_rng(seed)
    t0 = time.perf_counter()
    mpc = ArmMpc(arm, settings, limits=limits, torque_limits=torque_limits)
    setup_s = time.perf_counter() - t0      # every horizon bucket's OSQP setup
    t0 = time.perf_counter()
    first = mpc.plan(start, terminal, tau)
    cold_wall = time.perf_counter() - t0
    if warm_time_limit > 0:
        mpc.qp.set_time_limit(warm_time_limit)
    iters, osqp_t, wall, solves, statuses, changed, starts = [], [], [], [], [], [], []
    by_bucket: dict[int, list[float]] = {}
    free = 0
    bucket = mpc.qp.current
    for plan, wall_s, _ in _warm_cycles(mpc, first.trajectory, terminal, tau, cycles, noise, rng):
        if mpc.qp.current is not bucket:      # this cycle moved to another horizon bucket
            changed.append(wall_s)
            bucket = mpc.qp.current
        by_bucket.setdefault(bucket.m, []).append(wall_s)
        wall.append(wall_s)
        iters.append(plan.iterations)
        osqp_t.append(plan.solve_time)
        solves.append(plan.qp_solves)
        statuses.append(plan.status.value)
        code = mpc.qp.current.last_exact
        starts.append("none" if code is None else OUTCOMES.get(code, "none"))
        free += mpc.qp.current.last_free
    return {
        "cold": {"status": first.status.value, "iterations": first.iterations,
                 "qp_solves": first.qp_solves, "osqp_s": first.solve_time, "wall_s": cold_wall},
        "warm_iterations": _stats(iters), "warm_osqp_s": _stats(osqp_t),
        "warm_wall_s": _stats(wall), "warm_qp_solves": _stats(solves),
        "warm_solved": sum(s == "solved" for s in statuses), "cycles": len(statuses),
        "setup_s": setup_s, "buckets": [qp.m for qp in mpc.qp.buckets],
        "bucket_change_wall_s": _stats(changed),
        "warm_wall_s_by_bucket": {str(m): _stats(v) for m, v in sorted(by_bucket.items())},
        "warm_statuses": {k: statuses.count(k) for k in sorted(set(statuses))},
        # how each cycle's OSQP was started: "exact" at the QP's optimum (`_mpc_active`),
        # else why not (then from the step of `_mpc_warm`)
        "warm_starts": {k: starts.count(k) for k in sorted(set(starts))},
        # cycles whose last OSQP solve was the problem without torque rows (at an exact
        # start that meets them; torque runs only)
        "warm_solves_without_torque_rows": free,
    }


def _warm_cycles(mpc, traj, terminal, tau, cycles: int, noise: float, rng):
    """Warm re-plans one camera frame apart, the arm following the last solved plan.

    Each cycle starts from `traj` sampled at the time since its t_a, with the terminal state
    perturbed by `noise` × N(0, (0.01 rad, 0.05 rad/s)); yields (plan, wall time of the
    `plan` call [s], remaining τ [s]).
    """
    age = 0.0    # time since the t_a of the plan the arm follows
    for _ in range(cycles):
        age += FRAME
        if traj is None or tau - FRAME < 2 * mpc.qp.spacing or age > traj.duration:
            return
        start = np.stack(traj.sample(age), axis=-1)
        tau -= FRAME
        term = terminal + noise * rng.normal(size=terminal.shape) * np.array([0.01, 0.05])
        t0 = time.perf_counter()
        plan = mpc.plan(start, term, tau, elapsed=age)
        wall = time.perf_counter() - t0
        yield plan, wall, tau
        if plan.trajectory is not None and plan.status.value == "solved":
            traj, age = plan.trajectory, 0.0   # else the arm keeps following the old plan


def _target_verdicts(replans: dict[str, dict]) -> dict:
    """OSQP-only and whole-call warm re-plan times (median, p90) per case, each against
    `TARGET_WARM_S` (met: the median under it; p90_under_target also given)."""
    out = {"target_s": TARGET_WARM_S,
           "rule": "met = median of the warm re-plans under target_s; whole_call = the "
                   "whole ArmMpc.plan call, osqp = OSQP's update + solve time only"}
    for name, rep in replans.items():
        row = {}
        for key, field in (("osqp", "warm_osqp_s"), ("whole_call", "warm_wall_s")):
            st = rep[field]
            row[key] = {"median_s": st["median"], "p90_s": st["p90"],
                        "met": st["median"] is not None and st["median"] < TARGET_WARM_S,
                        "p90_under_target": st["p90"] is not None and st["p90"] < TARGET_WARM_S}
        row["cycles"] = rep["cycles"]
        row["solved"] = rep["warm_solved"]
        out[name] = row
    return out


def _noisy_seeds(arm, seeds: tuple[int, ...] = (42, 1, 2, 3, 4), cycles: int = 30) -> dict:
    """The noisy-terminal re-planning of `_replan` over several seeds: statuses, and the
    iterations, OSQP times and whole-call times of the solved and of the other cycles
    separately."""
    rows = []
    for seed in seeds:
        rng = np.random.default_rng(seed)
        mpc = ArmMpc(arm, torque_limits=False)
        first = mpc.plan(START, TERMINAL, TAU).trajectory
        for plan, wall, tau in _warm_cycles(mpc, first, TERMINAL, TAU, cycles, 1.0, rng):
            rows.append((plan.status.value, plan.iterations, plan.solve_time, tau, wall))
    statuses = [r[0] for r in rows]
    out = {"seeds": list(seeds), "statuses": {k: statuses.count(k) for k in sorted(set(statuses))}}
    for name, keep in (("solved", lambda r: r[0] == "solved"),
                       ("not_solved", lambda r: r[0] != "solved")):
        sel = [r for r in rows if keep(r)]
        osqp = [r[2] for r in sel]
        out[name] = {"iterations": _stats([r[1] for r in sel]), "osqp_s": _stats(osqp),
                     "whole_call_s": _stats([r[4] for r in sel]),
                     "fraction_under_2ms": float(np.mean(np.asarray(osqp) < 2e-3)) if sel else None,
                     "tau_s": _stats([r[3] for r in sel])}
    return out


def grid_figures(arm, settings: SwingQPSettings) -> dict:
    """The MPC's grid: knot spacing, horizon, eps, and the size of its full-horizon QP (the
    largest bucket) with the torque rows."""
    full = ArmMpc(arm, settings, torque_limits=True).qp.full
    return {"knot_spacing_s": settings.knot_spacing, "max_horizon_s": settings.max_horizon,
            "eps": settings.eps, "knots": full.m + 1, "variables": full.n_var,
            "constraints_with_torque": full.n_con}


def _cold_times(arm, settings: SwingQPSettings) -> dict:
    """A fresh problem each call (setup excluded: `reset` then `plan`)."""
    mpc = ArmMpc(arm, settings, torque_limits=False)
    plan = mpc.plan(START, TERMINAL, TAU)

    def run() -> None:
        mpc.reset()
        mpc.plan(START, TERMINAL, TAU)

    used = mpc.qp.current      # the horizon bucket the plan ran in (not the full QP)
    timing = timeit_per_call(run, min_time=0.5)
    return {"status": plan.status.value, "iterations": plan.iterations,
            "osqp_s": plan.solve_time, "wall_best_s": timing["best_s"],
            "wall_median_s": timing["median_s"], "knots": used.m + 1,
            "variables": used.n_var, "constraints": used.n_con,
            "full_horizon": {"knots": mpc.qp.full.m + 1, "variables": mpc.qp.full.n_var,
                             "constraints": mpc.qp.full.n_con}}


def _reachable_area(progress: Progress) -> dict:
    from wambat.trajectory import quartic

    arm_limits = load_arm().limits
    gen = MpcGenerator(bisection_tol=2e-3)
    out: dict[str, Any] = {}
    for joint, starts in REACH_STARTS.items():
        lim = arm_limits[joint]
        phi = np.linspace(*lim.angle, REACH_POINTS)
        dphi = phi[1] - phi[0]
        rows = []
        for st in starts:
            start = StartState(*st)
            t0 = time.perf_counter()
            mpc_set = gen.reachable_velocities(start, REACH_TAU, lim, phi)
            mpc_time = time.perf_counter() - t0
            quartic_set = quartic.reachable_velocities(start, REACH_TAU, lim, phi)
            a_mpc = float(np.sum(mpc_set.measure()) * dphi)
            a_q = float(np.sum(quartic_set.measure()) * dphi)
            rows.append({"start": list(st), "area_mpc": a_mpc, "area_quartic": a_q,
                         "area_ratio": a_mpc / a_q if a_q > 0 else float("inf"),
                         "mpc_time_s": mpc_time})
            progress.update()
        out[f"joint{joint + 1}"] = rows
    out["tau_s"] = REACH_TAU
    out["phi_points"] = REACH_POINTS
    out["method"] = ("area = Σ |reachable ω-interval| · Δφ over the φ grid; MPC intervals by "
                     "bisection with QP feasibility (tol 2e-3 rad/s), quartic exact")
    return out


def warm_replan(arm: object | None = None) -> dict:
    """The warm re-planning runs alone (≈ 10 s): 30 re-plans one frame apart with the terminal
    state unchanged (`replan`) and with noise on it (`replan_noisy_terminal`), the same with
    the torque rows (`replan_torque_rows`, `replan_noisy_terminal_torque_rows`), the noisy
    re-plans from τ = 0.6 s, the longest horizon (`replan_noisy_terminal_tau_0.6`), the 2 ms
    verdicts on OSQP's time and on the whole call (`warm_replan_target`), and the noisy
    re-plans over 5 seeds (`replan_noisy_terminal_seeds`)."""
    arm = load_arm() if arm is None else arm
    runs = {
        "terminal_unchanged": _replan(arm, START, TERMINAL, TAU, 30, noise=0.0),
        "terminal_noisy": _replan(arm, START, TERMINAL, TAU, 30, noise=1.0),
        "terminal_unchanged_torque_rows": _replan(arm, TORQUE_START, TORQUE_TERMINAL, 0.45,
                                                  30, noise=0.0, torque_limits=True),
        "terminal_noisy_torque_rows": _replan(arm, TORQUE_START, TORQUE_TERMINAL, 0.45, 30,
                                              noise=1.0, torque_limits=True),
        f"terminal_noisy_tau_{LONG_TAU}": _replan(arm, START, TERMINAL, LONG_TAU, 30,
                                                  noise=1.0),
    }
    return {"warm_replan_target": _target_verdicts(runs),
            "replan": runs["terminal_unchanged"],
            "replan_noisy_terminal": runs["terminal_noisy"],
            "replan_torque_rows": runs["terminal_unchanged_torque_rows"],
            "replan_noisy_terminal_torque_rows": runs["terminal_noisy_torque_rows"],
            f"replan_noisy_terminal_tau_{LONG_TAU}": runs[f"terminal_noisy_tau_{LONG_TAU}"],
            "replan_noisy_terminal_seeds": _noisy_seeds(arm)}


def measure(progress_enabled: bool = True) -> dict:
    """Run every measurement; returns a JSON-able dict (times in seconds)."""
    arm = load_arm()
    progress = Progress("trajectory dynamics", total=15, enabled=progress_enabled)
    result: dict = {"mpc": {}}
    settings = SwingQPSettings()
    result["mpc"]["grid"] = grid_figures(arm, settings)
    result["mpc"]["cold"] = _cold_times(arm, settings)
    progress.update()
    warm = warm_replan(arm)
    result["mpc"]["warm_replan_target"] = warm["warm_replan_target"]
    result["mpc"]["replan"] = warm["replan"]
    result["mpc"]["replan_noisy_terminal"] = warm["replan_noisy_terminal"]
    for key in ("replan_torque_rows", "replan_noisy_terminal_torque_rows",
                f"replan_noisy_terminal_tau_{LONG_TAU}", "replan_noisy_terminal_seeds"):
        result["mpc"][key] = warm[key]
    progress.update(3)
    free = ArmMpc(arm, torque_limits=False).plan(TORQUE_START, TORQUE_TERMINAL, 0.45)
    assert free.torque is not None and free.trajectory is not None   # the free plan solves
    tight = 0.8 * free.torque.peak[1]
    limits = (arm.limits[0], dataclasses.replace(arm.limits[1], torque=(-tight, tight)))
    bound = _replan(arm, TORQUE_START, TORQUE_TERMINAL, 0.45, 30, noise=0.0, limits=limits,
                    torque_limits=True)
    bound["j2_torque_limit"] = float(tight)
    bound["j2_peak_free"] = float(free.torque.peak[1])
    result["mpc"]["replan_torque_binding"] = bound
    progress.update()
    result["mpc"]["replan_noisy_terminal_time_limit_2ms"] = _replan(
        arm, START, TERMINAL, TAU, 30, noise=1.0, warm_time_limit=0.002)
    result["mpc"]["torque_linearization"] = _linearization_times(arm, free.trajectory)
    progress.update()
    sweep = {}
    for periods in (1, 5, 10):
        grid = SwingQPSettings(knot_periods=periods)
        sweep[f"{periods * 2}ms"] = {
            "exact": _replan(arm, START, TERMINAL, TAU, 28, noise=0.0, settings=grid),
            "noisy": _replan(arm, START, TERMINAL, TAU, 28, noise=1.0, settings=grid)}
    result["mpc"]["knot_spacing_sweep"] = sweep
    progress.update()

    swing = free.trajectory
    result["torque_check"] = {
        "closed_form_s": timeit_per_call(lambda: check_torque(arm, swing))["median_s"],
        "rnea_s": timeit_per_call(lambda: check_torque(arm, swing, method="rnea"),
                                  min_time=0.3, repeat=3)["median_s"],
        "samples": int(check_torque(arm, swing).times.size), "step_s": 5e-4,
    }
    progress.update()
    motion = ready_motion(arm, REST, READY)
    result["ready_motion"] = {
        "time_s": timeit_per_call(lambda: ready_motion(arm, REST, READY), min_time=0.5,
                                  repeat=3)["median_s"],
        "duration_s": motion.duration,
        "worst_use": {k: v.tolist() for k, v in motion.worst.items()},
        "end_error_rad": motion.end_error, "from": REST.tolist(), "to": READY.tolist(),
    }
    progress.update()
    result["reachable_area"] = _reachable_area(progress)
    progress.close()
    return result


def _linearization_times(arm, swing) -> dict:
    """Time of the torque rows about a 0.45 s plan: RNEA derivatives at every knot or every
    10th (interpolated between), and the largest difference of the interpolated Jacobians."""
    out = {}
    rows = {}
    margin = np.zeros(2)
    for stride in (1, 10):
        mpc = ArmMpc(arm, torque_limits=True, torque_stride=stride)
        offsets = mpc.qp.bucket_for(swing.duration).knot_offsets(swing.duration)
        ref = np.stack(swing.sample(np.maximum(offsets, 0.0)), axis=-1)  # the plan's bucket
        rows[stride] = mpc._linearize(ref, margin)
        t = timeit_per_call(functools.partial(mpc._linearize, ref, margin), min_time=0.3,
                            repeat=3)
        out[f"stride_{stride}_s"] = t["median_s"]
    out["knots"] = int(rows[1].tau.shape[0])
    out["max_jacobian_difference"] = {
        name: float(np.max(np.abs(getattr(rows[1], name) - getattr(rows[10], name))))
        for name in ("d_angle", "d_velocity", "d_acceleration")}
    return out
