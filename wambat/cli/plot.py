"""`wambat plot NAME`: figures as PNG files (matplotlib, Agg backend).

- `estimate`: the hybrid estimator on a synthetic flight, estimated vs true position, velocity
  and spin with ±3σ bands (Fig. 5-style); prints the summary errors.
- `coefficients`: online (augmented EKF) vs offline (Appendix G) e_d, e_m errors vs frames.
- `process-noise`: the table (no figure) of what the process-noise option changes.
- `real-flights`: the table (no figure) of the estimator on the measured ping-pong flights.

More kinds come from the modules `wambat/cli/_plot_*.py`: each defines
`register_plot(sub, common)`, which adds its kind to the `plot` subparsers `sub`.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil

from wambat.cli._args import SEED, count, plot_file, real
from wambat.config import OBJECT_NAMES
from wambat.errors import InputError

MAX_FRAMES = 1000  # 7 s at 142 frames/s, longer than any flight
MAX_FLIGHTS = 1000  # synthetic flights per object of a study


def _estimate(args: argparse.Namespace) -> dict:
    from wambat.estimation.hybrid import HybridSettings
    from wambat.studies.estimation_report import estimate_run, plot_estimate

    if args.frames < 10:
        raise InputError(f"--frames = {args.frames} must be >= 10")
    changes = {"process_noise": args.process_noise} if args.process_noise else {}
    if args.online_coefficients:
        changes["estimate_coefficients"] = True
    settings = HybridSettings.from_config(args.object, overrides=args.config, **changes)
    run = estimate_run(args.object, seed=args.seed, n_frames=args.frames, settings=settings)
    out = plot_estimate(run, args.out)
    return {"figure": str(out), **run.summary}


def _coefficients(args: argparse.Namespace) -> dict:
    from wambat.studies.estimation_report import plot_coefficients
    from wambat.studies.online_coefficients import coefficient_study

    if args.flights < 1:
        raise InputError(f"--flights = {args.flights} must be >= 1")
    study = coefficient_study(n_flights=args.flights, seed=args.seed,
                              progress_enabled=not args.quiet)
    out = plot_coefficients(study, args.out)
    return {"figure": str(out), "flights_per_object": args.flights, "seed": args.seed, **study}


def _process_noise(args: argparse.Namespace) -> dict:
    from wambat.studies.estimation_studies import process_noise_study

    if args.flights < 3:
        raise InputError(f"--flights = {args.flights} must be >= 3")
    return process_noise_study(n_flights=args.flights, seed=args.seed)


def _real_flights(args: argparse.Namespace) -> dict:
    from wambat.studies.estimation_studies import real_flight_study

    return real_flight_study()


# its line in `wambat --help`, which reads it from this file without importing it
HELP = "draw a figure as PNG"


def register(subparsers, common) -> None:
    parser = subparsers.add_parser("plot", parents=[common], help=HELP)
    sub = parser.add_subparsers(dest="plot_name", metavar="NAME", required=True)

    p = sub.add_parser("estimate", parents=[common],
                       help="hybrid estimator vs truth on a synthetic flight (Fig. 5-style)")
    p.add_argument("--object", choices=OBJECT_NAMES, default="dumbbell")
    p.add_argument("--seed", type=SEED, default=42)
    p.add_argument("--frames", type=count(10, MAX_FRAMES), default=99,
                   help="frames of the flight (Fig. 5: 99)")
    p.add_argument("--process-noise", type=real(0.0, 100.0), default=0.0, metavar="Q",
                   help="white acceleration noise density q [m²/s³] (default 0, the paper)")
    p.add_argument("--online-coefficients", action="store_true",
                   help="estimate e_d, e_m in the filter state (Section 9.1)")
    p.add_argument("--out", type=plot_file, default="estimate.png")
    p.set_defaults(func=_estimate)

    p = sub.add_parser("coefficients", parents=[common],
                       help="online vs offline e_d, e_m estimates vs number of frames")
    p.add_argument("--flights", type=count(1, MAX_FLIGHTS), default=20,
                   help="synthetic flights per object")
    p.add_argument("--seed", type=SEED, default=42)
    p.add_argument("--out", type=plot_file, default="coefficients.png")
    p.set_defaults(func=_coefficients)

    p = sub.add_parser("process-noise", parents=[common],
                       help="table (no figure): NEES and errors vs process noise q and e_d error")
    p.add_argument("--flights", type=count(3, MAX_FLIGHTS), default=60)
    p.add_argument("--seed", type=SEED, default=42)
    p.set_defaults(func=_process_noise)

    p = sub.add_parser("real-flights", parents=[common],
                       help="table (no figure): the estimator on the measured ping-pong flights")
    p.set_defaults(func=_real_flights)

    import wambat.cli as cli_package

    for info in sorted(pkgutil.iter_modules(cli_package.__path__), key=lambda m: m.name):
        if info.name.startswith("_plot_"):
            importlib.import_module(f"wambat.cli.{info.name}").register_plot(sub, common)
