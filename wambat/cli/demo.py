"""`wambat demo`: the main job of `make demo` (see `wambat.sim.demo`)."""

from __future__ import annotations

from wambat.cli._args import SEED, out_folder, real
from wambat.config import load_experiments
from wambat.errors import InputError
from wambat.sim.demo import DemoSettings, run_demo


def register(subparsers, common) -> None:
    p = subparsers.add_parser("demo", parents=[common],
                              help="bat a simulated ping pong ball to the board, end to end")
    p.add_argument("--out", type=out_folder, default="out/demo",
                   help="folder for summary.json and scene.png (created if missing)")
    p.add_argument("--seed", type=SEED, default=DemoSettings.seed, help="noise seed")
    p.add_argument("--target-x", type=real(unit="m"), default=DemoSettings.target_x,
                   help="x of the hanging board [m] (Section 8: 1.9377 to 3.1577)")
    p.set_defaults(func=run)


def run(args) -> dict:
    lo, hi = load_experiments().targets[DemoSettings.target].x_range
    if not lo <= args.target_x <= hi:  # checked before the demo creates its folder
        raise InputError(f"--target-x = {args.target_x!r} must lie in [{lo}, {hi}] [m], where "
                         f"the {DemoSettings.target} can hang (config/experiments.toml)")
    settings = DemoSettings(seed=args.seed, target_x=args.target_x)
    return run_demo(settings, args.out, progress=not args.quiet)
