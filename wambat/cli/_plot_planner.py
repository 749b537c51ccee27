"""`wambat plot region` (Fig. 11) and `wambat plot plan-history` (Fig. 12): the planner's figures.

Registered into `wambat plot` by `register_plot`; the drawing is in
`wambat.studies.planner_plots`.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from wambat.cli._args import SEED, count, plot_file, real
from wambat.config import OBJECT_NAMES


def _region(args: argparse.Namespace) -> dict:
    from wambat.studies.planner_plots import region_figure

    return region_figure(args.object, args.t0, args.out, args.contact_samples,
                         args.omega2_samples)


def _history(args: argparse.Namespace) -> dict:
    from wambat.studies.planner_plots import history_figure

    return history_figure(args.object, args.out, mode=args.mode, seed=args.seed,
                          progress=not args.quiet, contact_samples=args.contact_samples,
                          omega2_samples=args.omega2_samples)


def register_plot(sub, common) -> None:
    p = sub.add_parser("region", parents=[common],
                       help="feasible region Ξ in (φ1, ω2) with both modes' choices (Fig. 11)")
    p.add_argument("--object", choices=OBJECT_NAMES, default="dumbbell")
    p.add_argument("--t0", type=real(0.0, 0.7, unit="s"), default=0.2,
                   help="time of the planning cycle on the simulated throw [s]")
    p.add_argument("--contact-samples", type=count(2, 2000), default=60)
    p.add_argument("--omega2-samples", type=count(2, 2000), default=60)
    p.add_argument("--out", type=plot_file, default=Path("region.png"))
    p.set_defaults(func=_region)

    p = sub.add_parser("plan-history", parents=[common],
                       help="planned (φ1, ω2) per frame over a simulated flight (Fig. 12)")
    p.add_argument("--object", choices=OBJECT_NAMES, default="dumbbell")
    p.add_argument("--mode", choices=("paper", "region"), default="region")
    p.add_argument("--seed", type=SEED, default=42)
    p.add_argument("--contact-samples", type=count(2, 2000), default=30)
    p.add_argument("--omega2-samples", type=count(2, 2000), default=30)
    p.add_argument("--out", type=plot_file, default=Path("history.png"))
    p.set_defaults(func=_history)
