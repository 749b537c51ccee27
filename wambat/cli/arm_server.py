"""`wambat arm-server`: the arm side of the link (issue 16; docs/arm-link.md).

Runs an `ArmServer` on a backend (registry `BACKENDS`; "sim" is the simulated WAM) bound to
127.0.0.1 unless `--host` says otherwise. The shared key comes from `--key-file` or the
environment variable named by `--key-env` (default WAMBAT_LINK_KEY); there is no default key
and the server refuses to start without one. Runs for `--duration` seconds (0: until
interrupted) and prints the link's counters. `--clock simulated` (backend "sim" only) serves
closed-loop episodes (`wambat bat --arm`, `wambat campaign --arm`): no 500 Hz thread, the
client's TICK requests step the simulated arm on the episode's clock.

Latency options (docs/arm-link.md, "latency"): `--switch-interval` (Python's thread switch
interval in this process, default SWITCH_INTERVAL: how long the network thread can wait for
the GIL while the control thread's backend runs Python), `--busy-poll S` (default
DEPLOYED_BUSY_POLL on the wall clock: after each message the network thread polls its
socket that long before sleeping in select, a whole core at 500 Hz), `--pin NET
CONTROL`, and `--trace N` (each step's time of the first N segments, in the `--json` output).

Once the server is built (its kernels warmed), every object alive is frozen out of Python's
collector (`wambat.link.realtime.quiet_collector`): a full collection of the whole process
takes 70-170 ms here, which would hold a segment past its t_a. `--lock-memory` locks the
process's memory (`mlockall`; opt-in, see docs/arm-link.md). The counters report the
collector's pauses and the page faults while serving (`gc`, `page_faults`) and whether the
memory was locked.
"""

from __future__ import annotations

import argparse
import logging
import math
import os
import resource
import sys
import time
from pathlib import Path

from wambat.cli._args import count, real
from wambat.errors import InputError
from wambat.link.protocol import check_key
from wambat.link.realtime import GcPauses, lock_memory, quiet_collector
from wambat.link.safety import DEFAULT_METHOD, METHODS
from wambat.link.server import (
    BUSY_POLL_MAX,
    CLOCKS,
    DEFAULT_WATCHDOG,
    DEPLOYED_BUSY_POLL,
    REALTIME_MAX,
    ArmServer,
)
from wambat.model.arm import load_arm

KEY_ENV = "WAMBAT_LINK_KEY"
DEFAULT_PORT = 5016
START_POSE = (0.0, 1.6)   # [rad] the simulated arm's pose at start (J1, J2)
WAIT_STEP = 0.5            # [s] the main thread's longest wait: a Ctrl-C (SIGINT) is acted
                           # on within it even when it woke another thread first
SWITCH_INTERVAL = 0.005    # [s] Python's own default, kept unless --switch-interval says
TRACE_MAX = 1_000_000      # segments a --trace may keep


def _sim_backend(arm, args):
    from wambat.sim.link_backend import SimulatedWam

    return SimulatedWam(arm, angle=tuple(args.start_pose))


BACKENDS = {"sim": _sim_backend}


# its line in `wambat --help`, which reads it from this file without importing it
HELP = "the arm side of the link: checked segments at 500 Hz"


def register(subparsers, common) -> None:
    p = subparsers.add_parser("arm-server", parents=[common], help=HELP)
    p.add_argument("--backend", default="sim", help=f"arm backend: {', '.join(BACKENDS)}")
    p.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1)")
    p.add_argument("--port", type=count(0, 65535), default=DEFAULT_PORT,
                   help="TCP port (0: any free one)")
    p.add_argument("--key-file", type=Path, help="file holding the shared key (>= 16 bytes)")
    p.add_argument("--key-env", default=KEY_ENV,
                   help=f"environment variable holding the key (default {KEY_ENV})")
    p.add_argument("--watchdog", type=real(0.0, 10.0, lo_open=True), default=DEFAULT_WATCHDOG,
                   help="stall [s] after which the arm is brought to rest")
    p.add_argument("--clock", choices=CLOCKS, default="wall",
                   help="wall: 500 Hz in real time; simulated: stepped by the client's ticks")
    p.add_argument("--realtime", type=count(0, REALTIME_MAX), default=0,
                   help="SCHED_FIFO priority of the server's threads (0: ordinary scheduling)")
    p.add_argument("--lock-memory", action="store_true",
                   help="mlockall the process's memory (no page of it is paged out)")
    p.add_argument("--check", default=DEFAULT_METHOD, help=f"segment check: {', '.join(METHODS)}")
    p.add_argument("--duration", type=real(0.0, 86400.0), default=0.0,
                   help="run time [s] (0: until Ctrl-C)")
    p.add_argument("--start-pose", type=float, nargs=2, default=list(START_POSE),
                   metavar=("PHI1", "PHI2"), help="simulated arm's start pose [rad]")
    p.add_argument("--switch-interval", type=real(1e-6, 0.1), default=SWITCH_INTERVAL,
                   help="Python's thread switch interval in this process [s]")
    p.add_argument("--busy-poll", type=real(0.0, BUSY_POLL_MAX), default=None,
                   help=f"after each message, poll the socket this long before waiting [s] "
                        f"(0: off; default {DEPLOYED_BUSY_POLL:g} on the wall clock, 0 on the "
                        f"simulated one; burns the network thread's core meanwhile: at 500 "
                        f"Hz a whole core)")
    p.add_argument("--pin", type=count(0, 4095), nargs=2, default=None,
                   metavar=("NET", "CONTROL"),
                   help="the network and control threads' CPUs (one CPU for both needs "
                        "--busy-poll 0)")
    p.add_argument("--trace", type=count(0, TRACE_MAX), default=0,
                   help="keep each step's time of the first N segments (in --json output)")
    p.set_defaults(func=run)


def read_key(key_file: Path | None, key_env: str) -> bytes:
    """The shared key from the file (trailing newline stripped) or the environment."""
    if key_file is not None:
        try:
            key = Path(key_file).read_bytes().rstrip(b"\r\n")
        except OSError as err:
            raise InputError(f"--key-file {str(key_file)!r} cannot be read: {err}") from err
    elif os.environ.get(key_env):
        key = os.environ[key_env].encode()
    else:
        raise InputError(f"no link key: give --key-file or set {key_env} (there is no default)")
    return check_key(key)


def busy_poll(given: float | None, clock: str) -> float:
    """The busy-poll window [s]: as given, else DEPLOYED_BUSY_POLL on the wall clock (a real
    arm server owns a core; measured in docs/arm-link.md) and 0 on the simulated clock,
    where nothing waits on the wall clock."""
    if given is not None:
        return float(given)
    return DEPLOYED_BUSY_POLL if clock == "wall" else 0.0


def run(args: argparse.Namespace) -> dict:
    if args.backend not in BACKENDS:
        raise InputError(f"--backend {args.backend!r} is unknown; valid: {', '.join(BACKENDS)}")
    if args.check not in METHODS:
        raise InputError(f"--check {args.check!r} is unknown; valid: {', '.join(METHODS)}")
    if args.duration < 0.0:
        raise InputError(f"--duration {args.duration!r} must be >= 0 [s]")
    if args.clock == "simulated" and args.backend != "sim":
        raise InputError(f"--clock simulated needs --backend sim, not {args.backend!r}")
    key = read_key(args.key_file, args.key_env)
    if not args.quiet:
        logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s")
    arm = load_arm()
    server = ArmServer(arm, BACKENDS[args.backend](arm, args), key, host=args.host,
                       port=args.port, watchdog=args.watchdog, method=args.check,
                       clock=args.clock, realtime=args.realtime, trace=args.trace,
                       busy_poll=busy_poll(args.busy_poll, args.clock),
                       pin=tuple(args.pin) if args.pin is not None else None)
    sys.setswitchinterval(args.switch_interval)
    memory_locked = lock_memory() if args.lock_memory else False
    quiet_collector()
    before = resource.getrusage(resource.RUSAGE_SELF)
    with GcPauses() as pauses, server:
        end = time.monotonic() + (args.duration if args.duration > 0.0 else math.inf)
        try:
            while (left := end - time.monotonic()) > 0.0:
                server.wait(min(left, WAIT_STEP))
        except KeyboardInterrupt:
            pass
    after = resource.getrusage(resource.RUSAGE_SELF)
    s = server.stats
    return {"address": f"{server.address[0]}:{server.address[1]}", "backend": args.backend,
            "clock": args.clock,
            "ticks": s.ticks, "late_ticks": s.late_ticks,
            "accepted_segments": s.accepted_segments, "heartbeats": s.heartbeats,
            "refused": {v.name: n for v, n in s.refused.items()},
            "watchdog_stops": s.watchdog_stops, "connections": s.connections,
            "dropped_replies": s.dropped_replies, "realtime_threads": s.realtime_threads,
            "faults": s.faults, "switch_interval_s": sys.getswitchinterval(),
            "busy_poll_s": server.busy_poll,
            "memory_locked": memory_locked, "gc": pauses.summary(),
            "page_faults": {"major": after.ru_majflt - before.ru_majflt,     # while serving
                            "minor": after.ru_minflt - before.ru_minflt},
            "check_disagreements": server.executor.disagreements,   # fast vs reference
            **({"trace": server.trace_rows().tolist()} if args.trace else {})}
