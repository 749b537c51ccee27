"""`wambat bench trajectory`: the trajectory layer's timings and reachable-area ratios.

Measures the real code paths: one exact quartic check (60)-(64) (single state, and per state
in a batch of 10⁴), the vectorized reachable set of ω_k for 10³ states (target < 0.5 ms;
the compiled backend and the NumPy reference side by side, and the compiled kernel's
first-call compile time in a fresh process),
one ruckig `calculate` with `minimum_duration` (1 DOF), and the areas of the terminal states
reachable at t* by ruckig and by the quartic for three start states per joint, with their
ratio. The MPC, torque and ready-motion figures of `wambat.bench._trajectory_dynamics` are
merged under "dynamics" when that module imports.
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import subprocess
import sys
import tempfile
from typing import Any

import numpy as np

from wambat.bench import timeit_per_call
from wambat.config import load_arm
from wambat.output import Progress
from wambat.trajectory.base import StartState, Terminal
from wambat.trajectory.compare import compare
from wambat.trajectory.quartic import generator as Q
from wambat.trajectory.ruckig_generator import _Solver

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
    phi = rng.uniform(limits.angle[0], limits.angle[1], 1000)
    many = StartState(rng.uniform(0, 2, 1000), rng.uniform(-3, 3, 1000),
                      rng.uniform(-40, 40, 1000))
    out.update(_reachable_timings(many, one, phi, tau, limits))
    solver = _Solver()
    jerk = max(-limits.jerk[0], limits.jerk[1])
    out["ruckig_calculate_s"] = timeit_per_call(
        lambda: solver.run((1.0, 0.5, 5.0), (1.4, 1.0, 0.0), limits, jerk, tau))["median_s"]
    out["ruckig_calculate_time_optimal_s"] = timeit_per_call(
        lambda: solver.run((1.0, 0.5, 5.0), (1.4, 1.0, 0.0), limits, jerk, None))["median_s"]
    return out


def _both_backends(fn) -> dict:
    """Best/median seconds of fn(backend) for the compiled and the NumPy path, same run."""
    backend = Q.resolve_backend("auto")
    out: dict[str, Any] = {}
    for name in dict.fromkeys((backend, "numpy")):
        t = timeit_per_call(functools.partial(fn, name))
        out[name] = {"best": t["best_s"], "median": t["median_s"]}
    return out


def _reachable_timings(many: StartState, one: StartState, phi: np.ndarray, tau: float,
                       limits) -> dict:
    """Reachable sets of ω_k for 10³ states (random starts and φ: ~44 % non-empty; and 10³ of
    the non-empty ones), 10³ φ from one start; both backends; the compiled path's first call."""
    backend = Q.resolve_backend("auto")
    first = Q.reachable_velocities(many, tau, limits, phi, backend="numpy")
    keep = np.resize(np.nonzero(~first.is_empty())[0], 1000)
    busy = StartState(*(np.asarray(a)[keep] for a in (many.angle, many.velocity,
                                                      many.acceleration)))
    phi_busy = phi[keep]
    sets = {
        "reachable_set_1000_states_s": lambda b: Q.reachable_velocities(many, tau, limits, phi,
                                                                        backend=b),
        "reachable_set_1000_nonempty_states_s": lambda b: Q.reachable_velocities(
            busy, tau, limits, phi_busy, backend=b),
        "reachable_set_1000_phi_one_start_s": lambda b: Q.reachable_velocities(
            one, tau, limits, phi, backend=b),
        "reachable_angles_1000_states_s": lambda b: Q.reachable_angles(
            many, tau, limits, rng_omega(limits), backend=b),
    }
    out: dict[str, Any] = {"reachable_set_backend": backend,
           "reachable_set_nonempty_fraction": float(np.mean(~first.is_empty()))}
    for key, fn in sets.items():
        out[key] = _both_backends(fn)
    if backend == "numba":      # the kernel's parts run on numba's threads; one thread too
        import numba

        threads = numba.get_num_threads()
        numba.set_num_threads(1)
        try:
            t = timeit_per_call(lambda: sets["reachable_set_1000_states_s"]("numba"))
        finally:
            numba.set_num_threads(threads)
        out["reachable_set_threads"] = threads
        out["reachable_set_1000_states_one_thread_s"] = {"best": t["best_s"],
                                                         "median": t["median_s"]}
    best = out["reachable_set_1000_states_s"][backend]["best"]
    out["reachable_set_target_s"] = TARGET_REACHABLE_1000_S
    out["reachable_set_meets_target"] = bool(best < TARGET_REACHABLE_1000_S)
    out["reachable_set_nonempty_meets_target"] = bool(
        out["reachable_set_1000_nonempty_states_s"][backend]["best"] < TARGET_REACHABLE_1000_S)
    if backend == "numba":
        out["reachable_set_first_call_s"] = first_call_seconds()
    return out


def rng_omega(limits) -> np.ndarray:
    """10³ terminal velocities over Ω (seeded), for the reverse set."""
    return np.random.default_rng(7).uniform(limits.velocity[0], limits.velocity[1], 1000)


_FIRST_CALL = """
import time
t0 = time.perf_counter()
import numpy as np
from wambat.config import load_arm
from wambat.trajectory.quartic import generator as Q
from wambat.trajectory.base import StartState
t1 = time.perf_counter()
Q.reachable_velocities(StartState(1.0), 0.3, load_arm().joints[1], np.array([1.0, 1.2]),
                       backend="numba")
t2 = time.perf_counter()
print(t1 - t0, t2 - t1)
"""


def first_call_seconds() -> dict:
    """The compiled kernel's first call in a fresh process: with an empty numba cache (the
    compile, as in a fresh clone) and again with that cache filled (later processes)."""
    out: dict[str, Any] = {}
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for key in ("empty_cache_compile", "disk_cache_load"):
            run = subprocess.run([sys.executable, "-c", _FIRST_CALL], env=env, check=True,
                                 capture_output=True, text=True)
            imports, call = json.loads("[" + run.stdout.split()[0] + ", " +
                                       run.stdout.split()[1] + "]")
            out[key] = call
            out["import_s"] = imports
    return out


def run(args: argparse.Namespace, progress_enabled: bool) -> dict:
    arm = load_arm()
    result: dict[str, Any] = {"timings_joint2": _timings(arm.joints[1])}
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
