"""`wambat view --episode DIR[:INDEX]`: replay a simulated episode in the browser.

DIR is a campaign's `--out` folder (its `episodes.jsonl` and the series files the records
name; `wambat.viewer.episode_scene`); INDEX picks the episode by its index (default: the
first). A DIR without `episodes.jsonl` (no campaign wrote one there) is refused before any
work. The live view is served on 127.0.0.1 and stopped before the command returns; `--html
FILE` writes the static page.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from wambat.cli.preview import add_show_arguments, hold_of

__all__ = ["episode_spec", "register", "run"]


def episode_spec(text: str) -> tuple[Path, int | None]:
    """DIR or DIR:INDEX (INDEX a non-negative integer)."""
    folder, sep, index = text.rpartition(":")
    if not sep or not index.isdigit():
        folder, index = text, ""
    if not folder:
        raise argparse.ArgumentTypeError(f"{text!r} must be DIR or DIR:INDEX")
    path = Path(folder)
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"{folder!r} is a file, not a campaign folder")
    if not (path / "episodes.jsonl").is_file():
        raise argparse.ArgumentTypeError(
            f"{folder!r} has no episodes.jsonl: give the --out folder of `wambat campaign`")
    return path, (int(index) if index else None)


# its line in `wambat --help`, which reads it from this file without importing it
HELP = "replay a simulated episode in a meshcat browser view"


def register(subparsers, common) -> None:
    p = subparsers.add_parser("view", parents=[common], help=HELP)
    p.add_argument("--episode", type=episode_spec, required=True, metavar="DIR[:INDEX]",
                   help="a campaign's --out folder and the episode's index")
    add_show_arguments(p)
    p.set_defaults(func=run)


def run(args) -> dict:
    from wambat.model.arm import load_arm
    from wambat.viewer.adapters import NoSwing
    from wambat.viewer.session import show

    folder, index = args.episode
    arm = load_arm()
    from wambat.viewer.episode_scene import load_episode, scene_from_episode

    record, series = load_episode(folder, index)
    scene = scene_from_episode(record, series, arm)
    if isinstance(scene, NoSwing):
        args.exit_code = 1
        return {"shown": False, "reason": scene.reason}
    result = show(arm, scene, html=args.html, hold=hold_of(args), play=not args.no_play,
                  quiet=args.quiet)
    return {"shown": True, **result.to_dict()}
