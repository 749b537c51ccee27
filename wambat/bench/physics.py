"""`wambat bench physics`: the impact and flight core (issue 3).

"impact" comes from `wambat.bench._impact.measure()`, "flight" from `wambat.bench._flight`.
"""

from __future__ import annotations

import argparse
import importlib

NAME = "physics"
HELP = "batched impact solves, flight predictor throughput and accuracy vs solve_ivp"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--skip-impact", action="store_true", help="flight part only")
    parser.add_argument("--skip-flight", action="store_true", help="impact part only")


def run(args: argparse.Namespace, progress_enabled: bool) -> dict:
    from wambat.bench import _flight

    out: dict = {}
    if not getattr(args, "skip_impact", False):
        try:
            impact = importlib.import_module("wambat.bench._impact")
        except ImportError as err:
            out["impact_missing"] = f"wambat.bench._impact is not available: {err}"
        else:
            out["impact"] = impact.measure(progress_enabled)
    if not getattr(args, "skip_flight", False):
        out["flight"] = _flight.measure(progress_enabled)
    return out
