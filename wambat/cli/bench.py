"""`wambat bench NAME`: performance figures as JSON (see `wambat.bench`).

The benchmarks' own options are checked at the door here, whatever their module declares:
`--seed` is a seed (0 to 2³² − 1), every other integer a count in [1, BENCH_MAX_COUNT], every
float a finite number in [0, BENCH_MAX_NUMBER] (durations [s], rates [Hz], start times: none
is negative, and a larger one would run for hours). A benchmark may check more in its `run`.
"""

from __future__ import annotations

import argparse
import platform
import time

import numpy as np

from wambat.bench import load_benchmarks
from wambat.cli._args import SEED, count, real

BENCH_MAX_COUNT = 10_000_000  # samples, batches, flights, cycles of one benchmark option
BENCH_MAX_NUMBER = 1e4        # [s], [Hz]: the largest duration, rate or time of an option


def _checked_types(parser: argparse.ArgumentParser) -> None:
    """Replace the plain int and float types of a benchmark's options by checked ones."""
    for action in parser._actions:  # argparse keeps them here; the public API has no accessor
        if action.type is int:
            action.type = SEED if action.dest == "seed" else count(1, BENCH_MAX_COUNT)
        elif action.type is float:
            action.type = real(0.0, BENCH_MAX_NUMBER)


# its line in `wambat --help`, which reads it from this file without importing it
HELP = "run a benchmark, print figures"


def register(subparsers, common) -> None:
    parser = subparsers.add_parser("bench", parents=[common], help=HELP)
    sub = parser.add_subparsers(dest="bench_name", metavar="NAME", required=True)
    benches = load_benchmarks()
    for name, module in benches.items():
        p = sub.add_parser(name, parents=[common], help=module.HELP)
        if hasattr(module, "add_arguments"):
            module.add_arguments(p)
            _checked_types(p)
        p.set_defaults(func=lambda args, m=module: _run_one(args, m))
    p = sub.add_parser("all", parents=[common], help="run every benchmark with its defaults")
    p.set_defaults(func=_run_all)


def _machine() -> dict:
    import os

    return {"python": platform.python_version(), "machine": platform.machine(),
            "cpus": os.cpu_count(), "numpy": np.__version__,
            "time": time.strftime("%Y-%m-%dT%H:%M:%S")}


def _run_one(args: argparse.Namespace, module) -> dict:
    result = module.run(args, not args.quiet)
    return {"benchmark": module.NAME, "machine": _machine(), **result}


def _run_all(args: argparse.Namespace) -> dict:
    out = {"machine": _machine()}
    for name, module in load_benchmarks().items():
        p = argparse.ArgumentParser()
        if hasattr(module, "add_arguments"):
            module.add_arguments(p)
        sub_args = p.parse_args([])
        for k, v in vars(args).items():
            sub_args.__dict__.setdefault(k, v)
        out[name] = module.run(sub_args, not args.quiet)
    return out
