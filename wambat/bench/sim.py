"""`wambat bench sim`: the simulated world's cost per throw in each camera mode (issue 14).

Two figures per camera mode, one process (= one core):

- `world_only`: a throw with a planner that never plans (`_NeverPlans`, part of this
  benchmark, not a planner): throw draw, true flight, camera, the hybrid estimator, the arm's
  500 Hz tracking of its rest pose and the contact search — the simulator's own cost;
- `with_planner` (unless `--skip-planner`): the same throw with `wambat.planning.Planner`
  (default settings) running one cycle per frame — what a campaign pays.

Throws per second per core are 1 / (seconds per throw); the 200-throw campaign's wall time
on this machine is estimated as 200 × (seconds per throw with the planner) / workers, and
with `--campaign-summary FILE` (a campaign's `summary.json`) its measured wall time is
reported beside it (`campaign_measured`).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

NAME = "sim"
HELP = "simulated throws per second per core in each camera mode; 200-throw campaign estimate"


class _NeverPlans:
    """Returns no plan every cycle: measures the world without planning."""

    def __init__(self, arm, obj, target) -> None:
        pass

    def plan(self, estimate, arm_state, t0):
        return _NoPlan()


class _NoPlan:
    found = False
    reason = "BENCHMARK_NEVER_PLANS"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--object", default="pingpong", choices=("pingpong", "dumbbell", "square"))
    parser.add_argument("--throws", type=int, default=3, help="throws timed per figure")
    parser.add_argument("--skip-planner", action="store_true", help="world-only figures")
    parser.add_argument("--skip-rendered", action="store_true", help="measurement mode only")
    parser.add_argument("--campaign-summary", default=None, metavar="FILE",
                        help="a campaign's summary.json: report its measured wall time too")


def _time(settings, factory, n: int, arm) -> dict:
    from wambat.sim.closed_loop import run_episode
    from wambat.sim.throws import throw_generators

    gens = throw_generators(0, n)
    times, plans = [], 0
    for k in range(n):
        t0 = time.perf_counter()
        ep = run_episode(settings, 0, k, gens[k], arm, factory)
        times.append(time.perf_counter() - t0)
        plans += ep.plans
    per = float(np.median(times))
    return {"seconds_per_throw_median": per, "seconds_per_throw": times,
            "throws_per_second_per_core": 1.0 / per, "plans": plans}


def campaign_measured(path: str) -> dict:
    """The measured figures of a campaign's summary.json (throws, workers, wall time [s],
    throws per second per core); InputError naming the file when it is not one."""
    import json
    from pathlib import Path

    from wambat.errors import InputError

    try:
        summary = json.loads(Path(path).read_text())
        fields = {k: summary[k] for k in ("object", "target", "throws", "seed", "workers",
                                          "wall_time_s", "throws_per_second_per_core")}
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise InputError(f"--campaign-summary {path!r} is not a campaign's summary.json: "
                         f"{err!r}") from err
    return {**fields, "file": str(path)}


def run(args: argparse.Namespace, progress_enabled: bool) -> dict:
    from wambat.model.arm import load_arm
    from wambat.sim.closed_loop import EpisodeSettings, default_planner

    measured = (None if getattr(args, "campaign_summary", None) is None
                else campaign_measured(args.campaign_summary))   # checked before the timing
    arm = load_arm()
    target = {"pingpong": "board", "dumbbell": "pins", "square": "net"}[args.object]
    n = max(1, int(args.throws))
    modes = ["measurement"] + ([] if args.skip_rendered else ["rendered"])
    out: dict = {"object": args.object, "target": target, "throws_timed": n,
                 "cores": os.cpu_count(), "modes": {}}
    for mode in modes:
        settings = EpisodeSettings(args.object, target, camera_mode=mode, record_series=False)
        fig = {"world_only": _time(settings, _NeverPlans, n, arm)}
        if not args.skip_planner:
            fig["with_planner"] = _time(settings, default_planner, n, arm)
        out["modes"][mode] = fig
    if not args.skip_planner:
        per = out["modes"]["measurement"]["with_planner"]["seconds_per_throw_median"]
        workers = os.cpu_count() or 1
        out["campaign_200_estimate_s"] = {"workers": workers, "wall_time_s": 200 * per / workers,
                                          "rule": "200 x median s per throw (measurement mode, "
                                                  "planner) / workers"}
    if measured is not None:
        out["campaign_measured"] = measured
    return out
