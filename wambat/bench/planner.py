"""`wambat bench planner`: per-cycle planning time of Algorithm 1 in paper and region mode.

Over simulated flights of each object (thrown from the launcher side to a batting point near
the arm, integrated with the reference flight model (35)), one planning cycle per camera frame
from `--start` for `--cycles` frames, from the true state (a perfect estimate), the arm at
rest at the ready pose in the first cycle and then following its last plan (Algorithm 1
lines 16-21). Reports per mode the cycle time percentiles (p50, p95, p99, max) [ms] of wall
time and, under "cpu", of this process's CPU time (the machine is shared), the
fraction of cycles with a plan, and the mean area of the region Ξ each mode finds in the
(φ1, ω2) plane [rad²/s], per object and overall, against the issue's targets (paper mode
p95 ≤ 2 ms, region mode p95 ≤ 7 ms on this machine). "cpu_cold" is each flight's first cycle
(no running plan: t* initialised from the predicted flight, the arm at rest), "cpu_warm"
the following cycles of the flight (consecutive camera frames, the arm on its last plan),
"cpu_no_plan" the cycles that returned a `NoPlan` (they try up to `max_tries` batting times:
"t_star_tried" counts the t* per cycle).

Two samplings of a flight's cycles (`--sampling`): "frames" (the default, the bench's sample
since issue 13) takes `--cycles` consecutive frames from `--start`, so one cycle in `--cycles`
is cold; "flight" takes every frame from `--start` until the closed loop stops replanning
(the running plan's t* within `REPLAN_MARGIN` of t0 + τ_p, as `wambat.sim.closed_loop`), or,
without a plan, until `FLIGHT_TAIL` after the batting point's time: the cycles a real flight
plans (≈ 80 per flight here, one of them cold). `docs/planner.md` reports both.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
from scipy.optimize import least_squares

from wambat.config import load_camera, load_object
from wambat.model.arm import load_arm
from wambat.model.flight import simulate_reference
from wambat.output import Progress
from wambat.planning import (
    NoPlan,
    ObjectState,
    Plan,
    Planner,
    PlannerConfig,
    PlannerSettings,
    Replanner,
)

NAME = "planner"
HELP = "planning cycle time (p50/p95/p99/max) in paper and region mode, region area, plans found"

TARGETS_MS = {"paper": 2.0, "region": 7.0}   # p95 targets of the issue
READY = (0.0, 1.6)                           # [rad] ready pose
LAUNCH = (3.9, 0.35)                         # [m] release point
# object -> (target, target x [m], batting point [m], spin [rad/s])
SCENARIOS = {"pingpong": ("board", 2.5, (0.30, 0.40), 0.0),
             "dumbbell": ("pins", 2.6, (0.40, 0.60), 0.0),
             "square": ("net", 2.7, (0.40, 0.60), -2.0)}
FLIGHT_TIME = 0.75                           # [s] launch to batting point
FLIGHT_TAIL = 0.25      # [s] --sampling flight: frames at most this long after FLIGHT_TIME
SAMPLINGS = ("frames", "flight")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--flights", type=int, default=2, help="flights per object")
    parser.add_argument("--cycles", type=int, default=10,
                        help="cycles (frames) per flight with --sampling frames")
    parser.add_argument("--sampling", choices=SAMPLINGS, default="frames",
                        help="frames: --cycles frames from --start; flight: every frame from "
                             "--start until the loop stops replanning (module docstring)")
    parser.add_argument("--start", type=float, default=0.20, help="first cycle's t0 [s]")
    parser.add_argument("--modes", nargs="+", default=["paper", "region"],
                        choices=["paper", "region"])
    parser.add_argument("--contact-samples", type=int, default=50)
    parser.add_argument("--omega2-samples", type=int, default=50)
    parser.add_argument("--seed", type=int, default=42)
    parser.add_argument("--table-threads", type=int, default=1,
                        help="numba threads for the task table's v* (PlannerSettings."
                             "table_threads; > 1: a chain of rows per spin)")
    parser.add_argument("--warmup-cycles", type=int, default=1,
                        help="unmeasured cycles per mode before the first flight (the first "
                             "object's first frames: numba's compilation and cache loads)")
    parser.add_argument("--estimate-noise", type=float, nargs=2, default=(0.0, 0.0),
                        metavar=("POSITION_M", "VELOCITY_M_S"),
                        help="standard deviations of an error added to each frame's "
                             "state, independently per frame (default: perfect estimates)")


def _throw(obj, batting_point, omega: float) -> tuple[np.ndarray, np.ndarray]:
    p0, target = np.array(LAUNCH), np.array(batting_point)

    def miss(v0):
        p, _ = simulate_reference(p0, v0, omega, obj.e_d, obj.e_m, np.array([FLIGHT_TIME]))
        return p[-1] - target

    guess = (target - p0) / FLIGHT_TIME + np.array([0.0, 0.5 * 9.81 * FLIGHT_TIME])
    return p0, least_squares(miss, guess, xtol=1e-12).x


def _load() -> float | None:
    """The 1-minute load average (the machine is shared: wall times depend on it)."""
    try:
        return float(os.getloadavg()[0])
    except OSError:
        return None


def _percentiles(times: list[float]) -> dict:
    if not times:
        return {}
    ms = 1e3 * np.asarray(times)
    return {"p50_ms": float(np.percentile(ms, 50)), "p95_ms": float(np.percentile(ms, 95)),
            "p99_ms": float(np.percentile(ms, 99)), "max_ms": float(ms.max()),
            "cycles": int(ms.size)}


def _tries(tries: list[int]) -> dict:
    """The batting times tried per cycle: mean, max, and the cycles that tried more than one."""
    if not tries:
        return {}
    t = np.asarray(tries)
    return {"mean": float(t.mean()), "max": int(t.max()), "cycles_over_one": int(np.sum(t > 1))}


def _flight_cycles(planner: Planner, obj, p0, v0, omega, t0s, noise=(0.0, 0.0), rng=None,
                   whole: bool = False) -> list[tuple[float, float, Plan | NoPlan]]:
    """(wall, CPU time [s], result) of the cycles at the frames t0s [s] of one flight; with
    `whole`, only up to where the closed loop stops replanning (module docstring)."""
    from wambat.sim.closed_loop import REPLAN_MARGIN  # the closed loop's own margin

    loop = Replanner(planner, READY)
    out = []
    p, v = simulate_reference(p0, v0, omega, obj.e_d, obj.e_m, np.asarray(t0s))
    if rng is not None and any(noise):        # an estimate's error, independent per frame
        p = p + rng.normal(0.0, noise[0], p.shape)
        v = v + rng.normal(0.0, noise[1], v.shape)
    tau_p = planner.config.tau_p
    for k, t0 in enumerate(t0s):
        if whole and loop.running is not None and loop.running.t_end - REPLAN_MARGIN < t0 + tau_p:
            break
        state = ObjectState(t=float(t0), position=p[k], velocity=v[k], theta=omega * t0,
                            omega=omega)
        tic, cpu = time.perf_counter(), time.process_time()
        result = loop.cycle(state, float(t0))
        out.append((time.perf_counter() - tic, time.process_time() - cpu, result))
    return out


def run(args: argparse.Namespace, progress_enabled: bool = True) -> dict:
    rng = np.random.default_rng(args.seed)
    noise_rng = np.random.default_rng(args.seed + 1)
    arm = load_arm()
    period = load_camera().frame_period
    whole = args.sampling == "flight"
    frames = (int(np.ceil((FLIGHT_TIME + FLIGHT_TAIL - args.start) / period)) + 1 if whole
              else args.cycles)
    t0s = args.start + period * np.arange(max(frames, 1))
    report: dict = {"settings": {"flights_per_object": args.flights, "sampling": args.sampling,
                                 "warmup_cycles": max(args.warmup_cycles, 1),
                                 "cycles": None if whole else args.cycles,
                                 "start_s": args.start, "frame_period_s": period,
                                 "contact_samples": args.contact_samples,
                                 "omega2_samples": args.omega2_samples,
                                 "table_threads": args.table_threads,
                                 "estimate_noise": list(args.estimate_noise)},
                    "targets_p95_ms": TARGETS_MS, "modes": {}}
    jitter = rng.normal(0.0, 0.02, (len(SCENARIOS), args.flights, 2))   # batting points [m]
    bar = Progress("bench planner", total=len(args.modes) * len(SCENARIOS) * args.flights,
                   enabled=progress_enabled)
    for mode in args.modes:
        settings = PlannerSettings(mode=mode, contact_samples=args.contact_samples,
                                   omega2_samples=args.omega2_samples,
                                   table_threads=args.table_threads)
        mode_times: list[float] = []
        mode_cpus: list[float] = []
        mode_area: list[float] = []
        mode_found, per_object = 0, {}
        mode_hits = mode_lookups = 0  # task tables reused from an earlier cycle / asked for
        mode_cold: list[float] = []   # CPU time of each flight's first cycle (arm at rest)
        mode_warm: list[float] = []   # of the following ones (a running plan to follow)
        mode_no_plan: list[float] = []   # of the cycles that found no state (NoPlan)
        mode_tries: list[int] = []    # batting times t* each cycle tried (Algorithm 1 l. 8-15)
        for i, (name, (target, x, point, omega)) in enumerate(SCENARIOS.items()):
            obj = load_object(name)
            config = PlannerConfig.load(name, target, x, settings=settings, arm=arm)
            if not mode_times:       # first calls compile and import: not planning cycles
                _flight_cycles(Planner(config), obj, *_throw(obj, point, omega), omega,
                               t0s[:max(args.warmup_cycles, 1)])
            planner = Planner(config)
            times, cpus, found, areas = [], [], 0, []
            for f in range(args.flights):
                p0, v0 = _throw(obj, np.array(point) + jitter[i, f], omega)
                cycles = _flight_cycles(planner, obj, p0, v0, omega, t0s,
                                        tuple(args.estimate_noise), noise_rng, whole)
                for k, (dt, dcpu, result) in enumerate(cycles):
                    times.append(dt)
                    cpus.append(dcpu)
                    (mode_cold if k == 0 else mode_warm).append(dcpu)
                    mode_tries.append(int(result.tries))
                    if isinstance(result, Plan):
                        found += 1
                        areas.append(result.region_area)
                    else:
                        mode_no_plan.append(dcpu)
                bar.update()
            reuse = planner.tables
            if reuse is not None:
                mode_hits, mode_lookups = mode_hits + reuse.hits, mode_lookups + reuse.lookups
            per_object[name] = {**_percentiles(times),
                                "cpu": _percentiles(cpus),
                                "fraction_with_plan": found / len(times),
                                "mean_region_area": float(np.mean(areas)) if areas else None}
            mode_times += times
            mode_cpus += cpus
            mode_found += found
            mode_area += areas
        summary = _percentiles(mode_times)
        report["modes"][mode] = {
            **summary, "cpu": _percentiles(mode_cpus),
            "cpu_cold": _percentiles(mode_cold), "cpu_warm": _percentiles(mode_warm),
            "cpu_no_plan": _percentiles(mode_no_plan), "t_star_tried": _tries(mode_tries),
            "task_tables_reused": {"hits": mode_hits, "lookups": mode_lookups},
            "load_average_1min": _load(),
            "fraction_with_plan": mode_found / max(len(mode_times), 1),
            "mean_region_area": float(np.mean(mode_area)) if mode_area else None,
            "meets_target": bool(summary and summary["p95_ms"] <= TARGETS_MS[mode]),
            "objects": per_object}
    bar.close()
    return report
