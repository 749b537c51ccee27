"""`wambat preview`: plan one swing and show it in the browser before anything moves.

The swing is planned by `wambat.planning.Planner` on the demo's throw (its seed and board
position, `wambat.viewer.planned_scene`; the scenario arguments of `wambat plan` once that
command exists), drawn
in a meshcat view served on 127.0.0.1 (its URL is printed on stderr at once), and, with
`--html FILE`, written as a self-contained page that opens offline. The server is stopped
before the command returns.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from wambat.cli._args import SEED, real
from wambat.config import load_experiments
from wambat.errors import InputError
from wambat.output import check_folder
from wambat.sim.demo import DemoSettings

__all__ = ["add_show_arguments", "hold_of", "html_file", "register", "run"]

DEFAULT_HOLD = 300.0              # [s] the live view is served this long without --html


def html_file(text: str) -> Path:
    """A page to write: ends in .html, its folder exists and is writable."""
    path = Path(text)
    if path.suffix.lower() not in (".html", ".htm"):
        raise argparse.ArgumentTypeError(f"{text!r} must end in .html")
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a folder, not a file")
    try:
        check_folder(path.parent if str(path.parent) else ".", name="folder of --html")
    except InputError as err:
        raise argparse.ArgumentTypeError(str(err)) from None
    if not path.parent.exists():
        raise argparse.ArgumentTypeError(f"{text!r}: folder {str(path.parent)!r} does not exist")
    return path


def add_show_arguments(p: argparse.ArgumentParser) -> None:
    """--html, --hold, --no-play: shared with `wambat view`."""
    p.add_argument("--html", type=html_file, metavar="FILE",
                   help="write a self-contained static page (opens offline)")
    p.add_argument("--hold", type=real(0.0, 86400.0, unit="s"), default=None,
                   help=f"serve the live view this long, Ctrl-C ends it (default "
                        f"{DEFAULT_HOLD:g} s, 0 with --html)")
    p.add_argument("--no-play", action="store_true",
                   help="open the page paused at t_a (play and scrub in meshcat's controls)")


def hold_of(args) -> float:
    if args.hold is not None:
        return float(args.hold)
    return 0.0 if args.html is not None else DEFAULT_HOLD


def register(subparsers, common) -> None:
    p = subparsers.add_parser("preview", parents=[common],
                              help="plan one swing and show it in a meshcat browser view")
    p.add_argument("--seed", type=SEED, default=DemoSettings.seed, help="noise seed of the throw")
    p.add_argument("--target-x", type=real(unit="m"), default=DemoSettings.target_x,
                   help="x of the hanging board [m] (Section 8: 1.9377 to 3.1577)")
    add_show_arguments(p)
    p.set_defaults(func=run)


def run(args) -> dict:
    from wambat.model.arm import load_arm
    from wambat.viewer.adapters import NoSwing
    from wambat.viewer.session import show

    lo, hi = load_experiments().targets[DemoSettings.target].x_range
    if not lo <= args.target_x <= hi:
        raise InputError(f"--target-x = {args.target_x!r} must lie in [{lo}, {hi}] [m], where "
                         f"the {DemoSettings.target} can hang (config/experiments.toml)")
    settings = DemoSettings(seed=args.seed, target_x=args.target_x)
    from wambat.viewer.planned_scene import scene_from_planner

    scene = scene_from_planner(settings)
    if isinstance(scene, NoSwing):
        args.exit_code = 1
        return {"shown": False, "reason": scene.reason}
    result = show(load_arm(), scene, html=args.html, hold=hold_of(args),
                  play=not args.no_play, quiet=args.quiet)
    return {"shown": True, **result.to_dict()}
