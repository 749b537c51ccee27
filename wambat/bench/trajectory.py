"""`wambat bench trajectory`: the trajectory layer's timings and reachable-area ratios.

Measures the real code paths: one exact quartic check (60)-(64) (single state, and per state
in a batch of 10⁴), the vectorized reachable set of ω_k for 10³ states (target < 0.5 ms),
one ruckig `calculate` with `minimum_duration` (1 DOF), and the areas of the terminal states
reachable at t* by ruckig and by the quartic for three start states per joint, with their
ratio. The MPC, torque and ready-motion figures of `wambat.bench._trajectory_dynamics` are
merged under "dynamics" when that module imports.
"""

from __future__ import annotations

import argparse

import numpy as np

from wambat.bench import timeit_per_call
from wambat.config import load_arm
from wambat.output import Progress
from wambat.trajectory import quartic as Q
from wambat.trajectory.base import StartState, Terminal
from wambat.trajectory.compare import compare
from wambat.trajectory.ruckig_gen import _Solver

NAME = "trajectory"
HELP = "quartic checks and reachable sets, ruckig calculate, ruckig/quartic reachable areas"

TARGET_REACHABLE_1000_S = 0.5e-3   # issue 4's target for 10³ states
# three representative start states (φ_a, ω_a, ψ_a) per joint, as in _trajectory_dynamics
STARTS = {1: [(0.5, 0.0, 0.0), (1.5, 0.8, 0.0), (0.2, -0.5, 2.0)],
          2: [(1.0, 0.0, 0.0), (2.0, 2.0, 0.0), (0.0, -3.0, 20.0)]}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--taus", type=float, nargs="+", default=[0.3],
                        help="durations τ [s] for the area ratios (default 0.3)")
    parser.add_argument("--n-phi", type=int, default=41,
                        help="φ samples for ruckig's reachable set (default 41)")
    parser.add_argument("--no-dynamics", action="store_true",
                        help="skip the MPC / torque / toppra figures")


def _timings(limits) -> dict:
    rng = np.random.default_rng(42)
    tau = 0.3
    one = StartState(1.0, 0.5, 5.0)
    out = {"quartic_check_one_s": timeit_per_call(
        lambda: Q.check_one(1.0, 0.5, 5.0, 1.4, 1.0, tau, limits))["median_s"],
           "quartic_check_one_vectorized_path_s": timeit_per_call(
        lambda: Q.check(one, Terminal(1.4, 1.0), tau, limits))["median_s"]}
    n = 10_000
    starts = StartState(rng.uniform(0, 2, n), rng.uniform(-3, 3, n), rng.uniform(-40, 40, n))
    terms = Terminal(rng.uniform(0, 2, n), rng.uniform(-3, 3, n))
    batch = timeit_per_call(lambda: Q.check(starts, terms, tau, limits))["median_s"]
    out["quartic_check_per_state_in_batch_of_1e4_s"] = batch / n
    phi = rng.uniform(*limits.angle, 1000)
    many = StartState(rng.uniform(0, 2, 1000), rng.uniform(-3, 3, 1000),
                      rng.uniform(-40, 40, 1000))
    t_many = timeit_per_call(lambda: Q.reachable_velocities(many, tau, limits, phi))
    t_one = timeit_per_call(lambda: Q.reachable_velocities(one, tau, limits, phi))
    out["reachable_set_1000_states_s"] = {"best": t_many["best_s"], "median": t_many["median_s"]}
    out["reachable_set_1000_phi_one_start_s"] = {"best": t_one["best_s"],
                                                 "median": t_one["median_s"]}
    out["reachable_set_target_s"] = TARGET_REACHABLE_1000_S
    out["reachable_set_meets_target"] = bool(t_many["best_s"] < TARGET_REACHABLE_1000_S)
    solver = _Solver()
    jerk = max(-limits.jerk[0], limits.jerk[1])
    out["ruckig_calculate_s"] = timeit_per_call(
        lambda: solver.run((1.0, 0.5, 5.0), (1.4, 1.0, 0.0), limits, jerk, tau))["median_s"]
    out["ruckig_calculate_time_optimal_s"] = timeit_per_call(
        lambda: solver.run((1.0, 0.5, 5.0), (1.4, 1.0, 0.0), limits, jerk, None))["median_s"]
    return out


def run(args: argparse.Namespace, progress_enabled: bool) -> dict:
    arm = load_arm()
    result = {"timings_joint2": _timings(arm.joints[1])}
    cases = [(j, s, tau) for tau in args.taus for j in (1, 2) for s in STARTS[j]]
    progress = Progress("reachable areas", total=len(cases), enabled=progress_enabled)
    areas = []
    for joint, s, tau in cases:
        quartic, ruckig, ratio = compare(StartState(*s), tau, arm.joints[joint - 1],
                                         n_phi_ruckig=args.n_phi)
        areas.append({"joint": joint, "tau": tau, "start": list(s),
                      "quartic_area": quartic.area, "ruckig_area": ruckig.area,
                      "area_ratio": ratio, "ruckig_seconds": ruckig.seconds})
        progress.update()
    progress.close()
    result["reachable_area_ruckig_vs_quartic"] = areas
    if args.no_dynamics:
        result["dynamics"] = "skipped (--no-dynamics)"
        return result
    try:
        from wambat.bench import _trajectory_dynamics
    except ImportError as err:
        result["dynamics"] = f"not available: {err}"
    else:
        result["dynamics"] = _trajectory_dynamics.measure(progress_enabled)
    return result
