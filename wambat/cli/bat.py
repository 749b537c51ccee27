"""`wambat bat`: one simulated throw in closed loop, each plan streamed to the arm (issue 16).

Throw `--throw` of campaign `--seed` (the same throw `wambat campaign --seed` runs as its
k-th). With `--arm tcp://127.0.0.1:PORT` each cycle's plan goes to `wambat arm-server
--clock simulated` and the server's simulated arm, reset to the episode's true arm, is
stepped tick by tick on the episode's clock; without it the arm side runs in process (the
same code: the two episodes are equal, tests/link/test_closed_loop.py). `--direct` runs the
campaign's own in-process arm instead (no link, no arm-side checks: each plan's trajectory
is tracked as planned and the arm holds its batting pose after t*), for comparison. Prints
the episode (as a line of a campaign's episodes.jsonl) with the link's figures.
"""

from __future__ import annotations

import functools
from pathlib import Path

from wambat.cli._args import SEED, count
from wambat.cli.arm_server import KEY_ENV, read_key
from wambat.cli.campaign import _planner_fields, add_throw_options
from wambat.config import load_experiments
from wambat.errors import InputError

# its line in `wambat --help`, which reads it from this file without importing it
HELP = "one simulated throw, closed loop, plans streamed to the arm"


def register(subparsers, common) -> None:
    p = subparsers.add_parser("bat", parents=[common], help=HELP)
    add_throw_options(p)
    p.add_argument("--seed", type=SEED, default=0, help="campaign seed")
    p.add_argument("--throw", type=count(0, 99999), default=0,
                   help="which throw of the campaign (0: the first)")
    p.add_argument("--arm", default=None, metavar="tcp://HOST:PORT",
                   help="arm server on the simulated clock (default: the arm side in process)")
    p.add_argument("--direct", action="store_true",
                   help="the campaign's in-process arm, without the link (for comparison)")
    p.add_argument("--key-file", type=Path, help="file holding the link key (with --arm)")
    p.add_argument("--key-env", default=KEY_ENV,
                   help=f"environment variable holding the key (default {KEY_ENV})")
    p.set_defaults(func=run)


def run(args) -> dict:
    from wambat.link.client import ArmClient, parse_address
    from wambat.model.arm import load_arm
    from wambat.sim.closed_loop import EpisodeSettings, default_planner, run_episode
    from wambat.sim.linked import run_linked_throw
    from wambat.sim.noise import NoiseModel, parse_noise
    from wambat.sim.throws import throw_generators

    if args.arm and args.direct:
        raise InputError("--arm and --direct exclude each other (--direct runs no link)")
    targets = load_experiments().targets
    target = args.target or next(n for n, t in targets.items() if t.object == args.object)
    if target not in targets or targets[target].object != args.object:
        raise InputError(f"--target {target!r} is not batted with {args.object!r}; valid: "
                         f"{', '.join(n for n, t in targets.items() if t.object == args.object)}")
    settings = EpisodeSettings(object_name=args.object, target_name=target,
                               camera_mode=args.camera, noise=NoiseModel(parse_noise(args.noise)),
                               rest=args.rest, record_series=False)
    factory = functools.partial(default_planner, **_planner_fields(args.planner))
    address = parse_address(args.arm) if args.arm else None
    key = read_key(args.key_file, args.key_env) if address else None
    arm = load_arm()
    if args.direct:
        rng = throw_generators(args.seed, args.throw + 1)[args.throw]
        episode = run_episode(settings, args.seed, args.throw, rng, arm, factory)
        where = "direct (in process, no link)"
    elif address is None:
        episode = run_linked_throw(settings, args.seed, args.throw, arm, factory)
        where = "link, arm side in process"
    else:
        assert key is not None
        with ArmClient(address, key) as client:
            episode = run_linked_throw(settings, args.seed, args.throw, arm, factory, client)
        where = f"link, arm server {args.arm}"
    refused = {k: n for k, n in episode.no_plans.items() if k.startswith("ARM_")}
    return {"arm": where, "episode": episode.record(), "refused_by_arm": refused}
