"""`wambat campaign`: N simulated throws of one object at one target (issue 14).

Prints the success rate with its 95 % Wilson interval and the failures by cause; with
`--out DIR` writes `episodes.jsonl`, the time series, `summary.json` and `outcome.png`.
"""

from __future__ import annotations

from wambat.cli._args import SEED, count, out_folder
from wambat.config import load_experiments
from wambat.errors import InputError
from wambat.sim.camera import CAMERA_MODES

OBJECTS = ("pingpong", "dumbbell", "square")


def register(subparsers, common) -> None:
    p = subparsers.add_parser("campaign", parents=[common],
                              help="simulated batting campaign: throws, success rate, causes")
    p.add_argument("--object", choices=OBJECTS, default="pingpong", help="the object thrown")
    p.add_argument("--target", default=None,
                   help="board | pins | net | rings (default: the object's experiment)")
    p.add_argument("--throws", type=count(1, 100000), default=20, help="number of throws")
    p.add_argument("--seed", type=SEED, default=0, help="campaign seed (throw k: spawn k)")
    p.add_argument("--camera", choices=CAMERA_MODES, default="measurement",
                   help="camera mode: measurement-level noise or rendered frames")
    p.add_argument("--noise", action="append", default=[], metavar="NAME=FACTOR",
                   help="scale or switch off a noise source (repeatable; 0 = off)")
    p.add_argument("--workers", type=count(0, 256), default=0,
                   help="local processes (0: one per core)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run on a Dask cluster (tcp://host:port) instead of local processes")
    p.add_argument("--planner", action="append", default=[], metavar="FIELD=VALUE",
                   help="planner setting, e.g. inertia=arm, mode=region (repeatable)")
    p.add_argument("--out", type=out_folder, default=None,
                   help="folder for episodes.jsonl, series/, summary.json, outcome.png")
    p.set_defaults(func=run)


def _planner_fields(items) -> dict:
    from wambat.planning.settings import PlannerSettings

    out: dict = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep:
            raise InputError(f"--planner {item!r} must read FIELD=VALUE (e.g. inertia=arm)")
        default = getattr(PlannerSettings(), name, None)
        if default is None:
            raise InputError(f"--planner {name!r} is not a planner setting")
        try:
            out[name] = type(default)(value) if not isinstance(default, tuple) else default
        except ValueError as err:
            raise InputError(f"--planner {item!r}: {value!r} is not a {type(default).__name__}") \
                from err
    PlannerSettings(**out)  # validates the values, naming a bad one
    return out


def run(args) -> dict:
    from wambat.sim.campaign import CampaignSettings, run_campaign
    from wambat.sim.closed_loop import EpisodeSettings
    from wambat.sim.noise import NoiseModel, parse_noise

    targets = load_experiments().targets
    target = args.target or next(n for n, t in targets.items() if t.object == args.object)
    noise = NoiseModel(parse_noise(args.noise))
    settings = CampaignSettings(
        episode=EpisodeSettings(object_name=args.object, target_name=target,
                                camera_mode=args.camera, noise=noise),
        throws=args.throws, seed=args.seed, workers=args.workers,
        planner=_planner_fields(args.planner))
    result = run_campaign(settings, out=args.out, progress=not args.quiet,
                          scheduler=args.scheduler)
    summary = result.summary()
    if args.out is not None:
        summary["outputs"] = {"episodes": str(args.out / "episodes.jsonl"),
                              "summary": str(args.out / "summary.json"),
                              "plot": str(args.out / "outcome.png")}
    return summary
