"""`wambat bench NAME`: performance figures as JSON (see `wambat.bench`)."""

from __future__ import annotations

import argparse
import platform
import time

import numpy as np

from wambat.bench import load_benchmarks


def register(subparsers, common) -> None:
    parser = subparsers.add_parser("bench", parents=[common], help="run a benchmark, print figures")
    sub = parser.add_subparsers(dest="bench_name", metavar="NAME", required=True)
    benches = load_benchmarks()
    for name, module in benches.items():
        p = sub.add_parser(name, parents=[common], help=module.HELP)
        if hasattr(module, "add_arguments"):
            module.add_arguments(p)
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
