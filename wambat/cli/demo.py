"""`wambat demo`: the main job of `make demo`.

By default a short closed-loop campaign for each object (`wambat.sim.demo_campaigns`: the
ball to the board, the dumbbell to the pins, the square to the net; 20 throws each under the
default noise model), its table printed and everything written under `--out`. `--single`
runs the one-throw, open-loop walk through every layer instead (`wambat.sim.demo`). A miss
is a result (exit status 0); only bad input or a failure to deliver the result is not.
"""

from __future__ import annotations

from wambat.cli._args import SEED, count, out_folder, real
from wambat.cli.campaign import CONFIGURATIONS, coefficients_online
from wambat.config import load_experiments
from wambat.errors import InputError
from wambat.output import check_folder
from wambat.sim.demo import DemoSettings, run_demo
from wambat.sim.demo_campaigns import DEMO_OBJECTS, DemoCampaigns, run_demo_campaigns

CAMPAIGN_OUT = "out/demo"
SINGLE_OUT = "out/demo/single"
PLANNERS = ("default", *CONFIGURATIONS)   # default: config/planner.toml as it stands
CAMPAIGN_OPTIONS = ("throws", "objects", "planner", "workers")


# its line in `wambat --help`, which reads it from this file without importing it
HELP = "short simulated batting campaigns for the three objects (--single: one throw)"


def register(subparsers, common) -> None:
    p = subparsers.add_parser("demo", parents=[common], help=HELP)
    p.add_argument("--single", action="store_true",
                   help="one ball throw, open loop, through every layer (the former demo)")
    p.add_argument("--out", type=out_folder, default=None,
                   help=f"output folder (default {CAMPAIGN_OUT}, with --single {SINGLE_OUT})")
    p.add_argument("--seed", type=SEED, default=None,
                   help=f"campaign seed (default {DemoCampaigns.seed}); with --single the "
                        f"noise seed (default {DemoSettings.seed})")
    p.add_argument("--throws", type=count(1, 100000), default=None,
                   help=f"throws per object (default {DemoCampaigns.throws})")
    p.add_argument("--objects", default=None, metavar="A,B",
                   help=f"objects to throw, comma-separated (default {','.join(DEMO_OBJECTS)})")
    p.add_argument("--planner", choices=PLANNERS, default=None,
                   help="planner configuration: best (the project's, default), paper (the "
                        "paper's choices) or default (config/planner.toml)")
    p.add_argument("--workers", type=count(0, 256), default=None,
                   help="local processes (default 0: one per core)")
    p.add_argument("--target-x", type=real(unit="m"), default=None,
                   help="with --single: x of the hanging board [m] (Section 8: 1.9377 to "
                        "3.1577)")
    p.set_defaults(func=run)


def _format(result: dict) -> None:
    print(result["table"])


def run(args) -> dict:
    if args.single:
        given = [f"--{n}" for n in CAMPAIGN_OPTIONS if getattr(args, n) is not None]
        if given:
            raise InputError(f"{', '.join(given)} applies to the campaigns, not to --single")
        target_x = DemoSettings.target_x if args.target_x is None else args.target_x
        lo, hi = load_experiments().targets[DemoSettings.target].x_range
        if not lo <= target_x <= hi:  # checked before the demo creates its folder
            raise InputError(f"--target-x = {target_x!r} must lie in [{lo}, {hi}] [m], where "
                             f"the {DemoSettings.target} can hang (config/experiments.toml)")
        seed = DemoSettings.seed if args.seed is None else args.seed
        settings = DemoSettings(seed=seed, target_x=target_x)
        return run_demo(settings, args.out or check_folder(SINGLE_OUT), progress=not args.quiet)
    if args.target_x is not None:
        raise InputError(f"--target-x = {args.target_x!r} applies to --single only (each "
                         "campaign throw draws its target's position)")
    objects = (DEMO_OBJECTS if args.objects is None else
               tuple(dict.fromkeys(o.strip() for o in args.objects.split(",") if o.strip())))
    planner = args.planner or "best"
    campaigns = DemoCampaigns(
        throws=args.throws or DemoCampaigns.throws,
        seed=DemoCampaigns.seed if args.seed is None else args.seed,
        workers=args.workers or 0, objects=objects, configuration=planner,
        planner=dict(CONFIGURATIONS.get(planner, {})),
        online_coefficients=coefficients_online(None, planner))   # as `wambat campaign`'s
    args.formatter = _format
    return run_demo_campaigns(campaigns, args.out or check_folder(CAMPAIGN_OUT),
                              progress=not args.quiet)
