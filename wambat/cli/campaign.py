"""`wambat campaign`: N simulated throws of one object at one target (issue 14).

Prints the success rate with its 95 % Wilson interval and the failures by cause; with
`--out DIR` writes `episodes.jsonl`, the time series, `summary.json` and `outcome.png`.
"""

from __future__ import annotations

from pathlib import Path

from wambat.cli._args import SEED, count, out_folder, real
from wambat.config import load_experiments
from wambat.errors import InputError
from wambat.sim.camera import CAMERA_MODES

# the arm's start rules (`wambat.sim.closed_loop.REST_RULES`, not imported: it loads the arm)
REST_RULES = ("ready", "neutral", "probe", "nearest")

OBJECTS = ("pingpong", "dumbbell", "square")
# --compare: the paper's choices against the project's best (PlannerSettings fields)
CONFIGURATIONS = {
    "paper": {"predictor": "closed_form", "generator": "quartic", "inertia": "infinite",
              "mode": "paper"},
    "best": {"predictor": "rk4", "generator": "quartic", "inertia": "arm", "mode": "region"},
}

# e_d, e_m of the closed loop (`EpisodeSettings.online_coefficients`); the best configuration
# estimates them online since session 9 (docs/results.md, "online coefficients in the loop")
COEFFICIENTS = ("table2", "online")


def coefficients_online(choice: str | None, label: str) -> bool:
    """Whether a campaign variant (`label` as `_variants` names it) estimates e_d, e_m online:
    `--coefficients` when given, else only the best configuration's variants."""
    if choice is not None:
        return choice == "online"
    return label.split("/")[0] == "best"


# its line in `wambat --help`, which reads it from this file without importing it
HELP = "simulated batting campaign: throws, success rate, causes"


def register(subparsers, common) -> None:
    p = subparsers.add_parser("campaign", parents=[common], help=HELP)
    add_throw_options(p)
    p.add_argument("--throws", type=count(1, 100000), default=20, help="number of throws")
    p.add_argument("--seed", type=SEED, default=0, help="campaign seed (throw k: spawn k)")
    p.add_argument("--workers", type=count(0, 256), default=0,
                   help="local processes (0: one per core)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run on a Dask cluster (tcp://host:port) instead of local processes")
    p.add_argument("--compare", default=None, metavar="A,B",
                   help=f"configurations side by side: {', '.join(CONFIGURATIONS)}")
    p.add_argument("--sweep", default=None, metavar="NAME=F1,F2,...",
                   help="one campaign per factor of a noise source (e.g. camera=0,0.5,1,2)")
    p.add_argument("--arm", default=None, metavar="tcp://HOST:PORT",
                   help="stream each plan to `wambat arm-server --clock simulated` (throws one "
                        "after another; --key-file or WAMBAT_LINK_KEY); 'local': the link's "
                        "arm side in process, throws one after another (default: the same "
                        "arm side in process, in the workers; the same episodes)")
    p.add_argument("--direct", action="store_true",
                   help="the old in-process arm: each plan tracked as planned, no arm-side "
                        "checks (for comparison; --rest ready needs it)")
    p.add_argument("--key-file", type=Path, default=None, help="link key file (with --arm)")
    p.add_argument("--coefficients", choices=COEFFICIENTS, default=None,
                   help="e_d, e_m: Table 2's, or estimated online (Section 9.1) and planned "
                        "with (default: online for --compare best, table2 otherwise)")
    p.add_argument("--aim-fraction", type=real(0.0, 1.0), default=0.0, metavar="F",
                   help="when no state reaches the target's centre d, aim at d +- F x its "
                        "half-extent (wambat.planning.aim; default 0: the centre only)")
    p.add_argument("--out", type=out_folder, default=None,
                   help="folder for episodes.jsonl, series/, summary.json, outcome.png")
    p.set_defaults(func=run)


def add_throw_options(p) -> None:
    """The options of what is thrown and how the world and the planner are set, shared by
    `wambat campaign` and `wambat bat`."""
    p.add_argument("--object", choices=OBJECTS, default="pingpong", help="the object thrown")
    p.add_argument("--target", default=None,
                   help="board | pins | net | rings (default: the object's experiment)")
    p.add_argument("--camera", choices=CAMERA_MODES, default="measurement",
                   help="camera mode: measurement-level noise or rendered frames")
    p.add_argument("--rest", choices=REST_RULES, default="neutral",
                   help="the arm's start (docs/simulator.md): neutral (default) = one rest "
                        "pose for every throw, the planner plans from rest there; ready = "
                        "that pose, then a ready motion chosen from the estimate (needs "
                        "--direct); nothing in either sees the true flight. ORACLES, for "
                        "comparison: probe = the clear pose from which a planner given the "
                        "TRUE state plans; nearest = the clear pose nearest the TRUE path's "
                        "batting poses")
    p.add_argument("--noise", action="append", default=[], metavar="NAME=FACTOR",
                   help="scale or switch off a noise source (repeatable; 0 = off)")
    p.add_argument("--planner", action="append", default=[], metavar="FIELD=VALUE",
                   help="planner setting, e.g. inertia=arm, mode=region (repeatable)")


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
        if isinstance(default, bool):
            if value.lower() not in ("true", "false"):
                raise InputError(f"--planner {item!r}: {value!r} must be true or false")
            out[name] = value.lower() == "true"
            continue
        if isinstance(default, tuple):
            raise InputError(f"--planner {name!r} takes a pair; set it in config/planner.toml")
        try:
            out[name] = type(default)(value)
        except ValueError as err:
            raise InputError(f"--planner {item!r}: {value!r} is not a {type(default).__name__}") \
                from err
    PlannerSettings(**out)  # validates the values, naming a bad one
    return out


def _variants(args) -> list[tuple[str, dict, dict]]:
    """(label, planner fields, noise factors) of each campaign the arguments ask for."""
    from wambat.sim.noise import parse_noise

    base_planner, base_noise = _planner_fields(args.planner), parse_noise(args.noise)
    planners = [("", base_planner)]
    if args.compare:
        names = [n.strip() for n in args.compare.split(",") if n.strip()]
        bad = [n for n in names if n not in CONFIGURATIONS]
        if bad or not names:
            raise InputError(f"--compare {args.compare!r}: configurations must be among "
                             f"{', '.join(CONFIGURATIONS)}")
        planners = [(n, {**CONFIGURATIONS[n], **base_planner}) for n in names]
    noises = [("", base_noise)]
    if args.sweep:
        name, sep, values = args.sweep.partition("=")
        if not sep or not values:
            raise InputError(f"--sweep {args.sweep!r} must read NAME=F1,F2,... "
                             f"(e.g. camera=0,0.5,1,2)")
        noises = [(f"{name}={v}", {**base_noise, **parse_noise([f"{name}={v}"])})
                  for v in values.split(",")]
    return [("/".join(x for x in (pl, nl) if x) or "run", pf, nf)
            for pl, pf in planners for nl, nf in noises]


def run(args) -> dict:
    from wambat.sim.campaign import CampaignSettings, run_campaign
    from wambat.sim.closed_loop import EpisodeSettings
    from wambat.sim.noise import NoiseModel

    targets = load_experiments().targets
    target = args.target or next(n for n, t in targets.items() if t.object == args.object)
    variants = _variants(args)
    settings = [CampaignSettings(
        episode=EpisodeSettings(object_name=args.object, target_name=target,
                                camera_mode=args.camera, noise=NoiseModel(noise),
                                rest=args.rest, arm="direct" if args.direct else "link",
                                online_coefficients=coefficients_online(args.coefficients,
                                                                        label),
                                aim_fraction=args.aim_fraction),
        throws=args.throws, seed=args.seed, workers=args.workers, planner=planner)
        for label, planner, noise in variants]  # all checked before the first throw
    link = _arm_link(args)
    summaries = {}
    for (label, _, _), s in zip(variants, settings, strict=True):
        out = None if args.out is None else (args.out if len(variants) == 1
                                             else args.out / label.replace("/", "_"))
        result = (run_campaign(s, out=out, progress=not args.quiet, scheduler=args.scheduler)
                  if link is None else link(s, out, not args.quiet))
        summary = result.summary()
        if out is not None:
            summary["outputs"] = {"episodes": str(out / "episodes.jsonl"),
                                  "summary": str(out / "summary.json"),
                                  "plot": str(out / "outcome.png")}
        summaries[label] = summary
    return summaries["run"] if list(summaries) == ["run"] else {"campaigns": summaries}


def _arm_link(args):
    """With --arm: run a campaign over the link (`sim.linked.run_linked_campaign`)."""
    if args.direct and (args.arm is not None):
        raise InputError("--arm and --direct exclude each other (--direct runs no link)")
    if args.rest == "ready" and not args.direct:
        raise InputError("--rest ready needs --direct: the link carries planned swings "
                         "only, not the ready motion")
    if args.arm is None:
        return None
    if args.scheduler:
        raise InputError("--arm and --scheduler exclude each other (one client holds the link)")
    from wambat.cli.arm_server import KEY_ENV, read_key
    from wambat.link.client import ArmClient, parse_address
    from wambat.sim.linked import run_linked_campaign

    if args.arm == "local":
        return lambda settings, out, progress: run_linked_campaign(settings, None, out, progress)
    address, key = parse_address(args.arm), read_key(args.key_file, KEY_ENV)

    def run(settings, out, progress):
        with ArmClient(address, key) as client:
            return run_linked_campaign(settings, client, out, progress)
    return run
