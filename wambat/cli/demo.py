"""`wambat demo`: the main job of `make demo` (see `wambat.sim.demo`)."""

from __future__ import annotations

from wambat.sim.demo import DemoSettings, run_demo


def register(subparsers, common) -> None:
    p = subparsers.add_parser("demo", parents=[common],
                              help="bat a simulated ping pong ball to the board, end to end")
    p.add_argument("--out", default="out/demo", help="folder for summary.json and scene.png")
    p.add_argument("--seed", type=int, default=DemoSettings.seed, help="noise seed")
    p.add_argument("--target-x", type=float, default=DemoSettings.target_x,
                   help="x of the hanging board [m] (Section 8: 1.9377 to 3.1577)")
    p.set_defaults(func=run)


def run(args) -> dict:
    settings = DemoSettings(seed=args.seed, target_x=args.target_x)
    return run_demo(settings, args.out, progress=not args.quiet)
