"""`wambat preview`: plan one swing and show it in the browser before anything moves.

The swing is one cycle of `wambat.planning.Planner` (`wambat.viewer.planned_scene`) on the
scenario of `wambat plan` (the object, the target, the object's `--state` at `--t0`, the arm
state, the planner's settings) or, without `--state`, on the demo's throw (its `--seed`),
drawn in a meshcat view served on 127.0.0.1 (its URL is printed on stderr at once), and, with
`--html FILE`, written as a self-contained page that opens offline. The server is stopped
before the command returns.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from wambat.cli._args import SEED, numbers, real
from wambat.config import load_experiments
from wambat.errors import InputError
from wambat.output import check_folder
from wambat.sim.demo import DemoSettings

__all__ = ["add_show_arguments", "build_scene", "hold_of", "html_file", "register", "run"]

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


# its line in `wambat --help`, which reads it from this file without importing it
HELP = "plan one swing and show it in a meshcat browser view"


def register(subparsers, common) -> None:
    from wambat.config import OBJECT_NAMES, TARGET_KINDS
    from wambat.planning.settings import (
        GENERATOR_NAMES,
        INERTIA,
        LIMITS,
        MODES,
        PREDICTOR_NAMES,
        PlannerSettings,
    )

    p = subparsers.add_parser("preview", parents=[common], help=HELP)
    g = p.add_argument_group("scenario (as wambat plan; without --state: the demo's throw)")
    g.add_argument("--object", choices=OBJECT_NAMES, default="pingpong")
    g.add_argument("--target", choices=TARGET_KINDS, default=None,
                   help="experiment target (default: the object's own)")
    g.add_argument("--target-x", type=real(unit="m"), default=None,
                   help="x of the target [m] (default: the demo's 2.5 m for the board, else "
                        "the middle of its range)")
    g.add_argument("--state", type=numbers((4, 6)), default=None,
                   metavar="x,y,vx,vy[,theta,omega]",
                   help="the object's state at --t0 (default: the demo's throw, estimated)")
    g.add_argument("--t0", type=real(0.0, 100.0, unit="s"), default=0.0)
    g.add_argument("--arm-state", type=numbers((2, 4, 6)), default=None,
                   metavar="phi1,phi2[,w1,w2[,psi1,psi2]]",
                   help="the arm at t0 (default: at rest in the ready pose)")
    g.add_argument("--seed", type=SEED, default=DemoSettings.seed,
                   help="noise seed of the demo's throw (without --state)")
    d = PlannerSettings()
    g.add_argument("--mode", choices=MODES, default=d.mode)
    g.add_argument("--predictor", choices=PREDICTOR_NAMES, default=d.predictor,
                   help="post-impact task test (53)")
    g.add_argument("--incoming-predictor", choices=PREDICTOR_NAMES, default=d.incoming_predictor)
    g.add_argument("--generator", choices=GENERATOR_NAMES, default=d.generator)
    g.add_argument("--inertia", choices=INERTIA, default=d.inertia)
    g.add_argument("--limits", choices=LIMITS, default=d.limits)
    add_show_arguments(p)
    p.set_defaults(func=run)


def _target(args) -> tuple[str, float | None]:
    targets = load_experiments().targets
    name = args.target or next(n for n, t in targets.items() if t.object == args.object)
    x = args.target_x
    if x is None and name == DemoSettings.target:
        x = DemoSettings.target_x
    lo, hi = targets[name].x_range
    if x is not None and not lo <= x <= hi:  # checked before any work
        raise InputError(f"--target-x = {x!r} must lie in [{lo}, {hi}] [m], where the "
                         f"{name} can stand (config/experiments.toml)")
    return name, x


def build_scene(args):
    """The scene of the scenario in `args` (a `SwingScene` or a `NoSwing`)."""
    import numpy as np

    from wambat.planning import ArmState, ObjectState, PlannerConfig, PlannerSettings
    from wambat.viewer import planned_scene
    from wambat.viewer.adapters import place_target

    name, x = _target(args)
    settings = PlannerSettings(mode=args.mode, predictor=args.predictor,
                               incoming_predictor=args.incoming_predictor,
                               generator=args.generator, inertia=args.inertia,
                               limits=args.limits)
    if args.state is None:
        if args.object != DemoSettings.object_name:
            raise InputError(f"--object = {args.object!r}: the demo's throw is the "
                             f"{DemoSettings.object_name}'s; give --state for another object")
        demo = DemoSettings(seed=args.seed, target=name,
                            target_x=x if x is not None else place_target(name).x)
        return planned_scene.scene_from_planner(demo, settings)
    placed = place_target(name, x)
    config = PlannerConfig.load(args.object, name, placed.x, settings=settings)
    s = args.state
    state = ObjectState(t=args.t0, position=np.array(s[:2]), velocity=np.array(s[2:4]),
                        theta=s[4] if len(s) == 6 else 0.0, omega=s[5] if len(s) == 6 else 0.0)
    a = list(args.arm_state or planned_scene.READY_POSE) + [0.0] * 6
    arm_state = ArmState(t=args.t0, angle=np.array(a[0:2]), velocity=np.array(a[2:4]),
                         acceleration=np.array(a[4:6]))
    return planned_scene.scene_from_state(config, state, placed, arm_state)


def run(args) -> dict:
    from wambat.model.arm import load_arm
    from wambat.viewer.adapters import NoSwing
    from wambat.viewer.session import show

    scene = build_scene(args)
    if isinstance(scene, NoSwing):
        args.exit_code = 1
        return {"shown": False, "reason": scene.reason}
    result = show(load_arm(), scene, html=args.html, hold=hold_of(args),
                  play=not args.no_play, quiet=args.quiet)
    return {"shown": True, **result.to_dict()}
