"""`wambat bench link`: the arm link's latency, message size and real-time streaming.

Starts `wambat arm-server` with the simulated WAM on 127.0.0.1 in its own process (or, with
`--server thread`, an `ArmServer` in this one) and a client that
replans a swing each cycle (`SwingStream`: alternating swings between two poses, each segment
the quartic (59) from the arm's reference at t_a to the phase's terminal state, as a planner
does). Reports, over `--segments` request/answer round trips:

- transport: client's send → the server has the whole message (the host's monotonic clock,
  the server's times from its signed status);
- send-to-execution: client's send → the segment is checked and installed as the motion the
  next 500 Hz tick runs from its t_a;
- round trip: send → the client has the signed verdict;

each as p50, p99, max [ms], against the targets p50 ≤ 0.25 ms (the paper's transmission,
Appendix G) and p99 < 1 ms; the segment message's size against the paper's 147 bytes; and,
with `--stream-seconds S`, S seconds of streaming at `--rate` Hz without waiting for answers:
segments sent, accepted, refused, lost or reordered, and the control loop's late ticks.

`parse_and_check` is the arm side's own work per segment, without sockets or threads: the
CPU time (`time.thread_time_ns`, its own cost given beside) of `decode` (framing, HMAC,
unpacking) and `Executor.submit` (continuity, the compiled check of the whole motion,
installation) for `--segments` streamed segments; on a machine shared with other work it is
the figure that does not depend on waiting for a core. `--realtime N` runs the server's
threads under SCHED_FIFO priority N (as a real-time arm loop runs) where the process may,
and the client too unless `--client-realtime M` gives its own (the client then also freezes
its warm-up objects out of the collector: `wambat.link.realtime`); `--lock-memory` mlockalls
the server and the real-time client.
While streaming the client never sends a stale plan: one whose t_a lies less than
`--min-lead` ahead of the arm's clock as it would leave is re-planned (`replanned_stale`).

`--breakdown` times each step of every round trip (`wambat.link.trace`: the server keeps
its steps' CLOCK_MONOTONIC times, the client its own, matched by sequence): the client's
validation and encoding (HMAC included), its send, the kernel's wake-up of the receive loop,
recv, framing, HMAC verification, the replay check, the parse-and-check, the installation,
the acknowledgement and its way back; as p50/p99/max [µs]. Off, the server's hot path only
tests that tracing is off. `--busy-poll S` (default: `wambat arm-server`'s,
DEPLOYED_BUSY_POLL; `--busy-poll 0` the old default), `--pin NET CONTROL` and
`--server-switch-interval S` pass the server's latency options (`wambat arm-server`).
"""

from __future__ import annotations

import argparse
import collections
import json
import math
import os
import resource
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from wambat.cli._args import count
from wambat.errors import InputError, StateError
from wambat.link.client import MIN_LEAD, ArmClient
from wambat.link.executor import Executor
from wambat.link.protocol import (
    SIZES,
    Decoded,
    Kind,
    Status,
    Verdict,
    authenticate,
    decode,
    encode,
)
from wambat.link.realtime import FIFO_MAX, GcPauses, enter_realtime, quiet_collector
from wambat.link.safety import SafetyLimits, check_motion
from wambat.link.segment import Motion, SwingSegment, hold
from wambat.link.server import BUSY_POLL_MAX, DEPLOYED_BUSY_POLL, ArmServer
from wambat.link.trace import Step
from wambat.model.arm import Arm, load_arm
from wambat.output import say
from wambat.trajectory.base import StartState, Terminal
from wambat.trajectory.quartic.generator import coefficients

NAME = "link"
HELP = "arm link: send-to-execution latency on loopback, message size, real-time streaming"

PAPER_PACKET_BYTES = 147
TARGET_P50_S = 0.25e-3
TARGET_P99_S = 1e-3
BENCH_KEY = b"wambat-bench-key-not-secret"   # loopback benchmark only
HOME = (0.5, 1.2)        # [rad] the stream's two poses (J1, J2)
AWAY = (0.7, 1.6)
LEAD = 0.01              # [s] t_a − send time (the paper's τ_p is 3.25 ms; margin for load)
SWITCH_INTERVAL = 0.005  # [s] Python's default; smaller values cost more switching under load
SERVER_START_TIMEOUT = 60.0   # [s] for the child server (imports, kernel compile)
SERVER_STOP_TIMEOUT = 30.0    # [s] for it to print its counters after SIGINT
CONTROL_PERIOD = 0.002    # [s] the arm's 500 Hz tick
PHASES_TRIED = 4         # phases a stream looks ahead for a feasible swing


@dataclass
class SwingStream:
    """A planner stand-in: swings between `home` and `away`, one per `phase` seconds.

    `next(now)` plans the segment from t_a = now + lead: the quartic (59) from the mirrored
    reference at t_a to (pose, 0) at the phase's end t* (the next phase's when fewer than
    `min_tau` s remain, or when swing and follow-through fail the arm's own checks
    `check_motion` under `SafetyLimits.from_arm(arm)`), with a follow-through;
    `accepted(segment)` updates the mirror.
    """

    arm: Arm
    home: np.ndarray | tuple[float, float]    # [rad] (2,)
    away: np.ndarray | tuple[float, float]
    phase: float = 0.6           # [s]
    follow: float = 0.3          # [s]
    min_tau: float = 0.1         # [s]
    lead: float = LEAD           # [s] t_a − now
    motion: Motion = field(default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        self.home, self.away = np.asarray(self.home, float), np.asarray(self.away, float)
        if self.motion is None:
            self.motion = hold(0.0, self.home)
        self.limits = SafetyLimits.from_arm(self.arm)

    def next(self, now: float) -> SwingSegment:
        t_a = now + self.lead
        n = math.floor(t_a / self.phase)
        t_star = (n + 1) * self.phase
        if t_star - t_a < self.min_tau:
            n, t_star = n + 1, t_star + self.phase
        angle, velocity, acceleration, _ = self.motion.state(t_a)
        starts = [StartState(angle[j], velocity[j], acceleration[j]) for j in range(2)]
        for _ in range(PHASES_TRIED):
            target = self.away if n % 2 == 0 else self.home
            c = np.stack([coefficients(starts[j], Terminal(target[j], 0.0), t_star - t_a)
                          for j in range(2)])
            segment = SwingSegment(t_a, t_star, self.follow, c)
            if check_motion(self.arm, segment.motion(), self.limits).ok:
                break
            n, t_star = n + 1, t_star + self.phase
        return segment

    def accepted(self, segment: SwingSegment) -> None:
        self.motion = segment.motion()


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--segments", type=int, default=500, help="round trips timed")
    parser.add_argument("--stream-seconds", type=float, default=0.0,
                        help="also stream this long in real time (0: skip)")
    parser.add_argument("--rate", type=float, default=150.0,
                        help="segments per second while streaming (the camera's 150 fps)")
    parser.add_argument("--lead", type=float, default=LEAD,
                        help="t_a ahead of each send [s] while streaming")
    parser.add_argument("--simulated-seconds", type=float, default=0.0,
                        help="also stream this much arm time faster than real time, no "
                             "sockets (0: skip)")
    parser.add_argument("--server", default="process",
                        help="where the arm server runs: process (its own, as deployed) or "
                             "thread (in this process, sharing its GIL)")
    parser.add_argument("--realtime", type=count(0, FIFO_MAX), default=0,
                        help="SCHED_FIFO priority of the server's threads (0: ordinary "
                             "scheduling); the client's too unless --client-realtime says")
    parser.add_argument("--client-realtime", type=count(0, FIFO_MAX), default=None,
                        help="the client's SCHED_FIFO priority, with its warm-up objects "
                             "frozen out of the collector (0: neither; default: --realtime's)")
    parser.add_argument("--lock-memory", action="store_true",
                        help="mlockall the server's memory, and the client's under "
                             "--client-realtime")
    parser.add_argument("--min-lead", type=float, default=MIN_LEAD,
                        help="while streaming, a plan whose t_a lies less than this ahead of "
                             "the arm's clock when it would be sent is re-planned [s]")
    parser.add_argument("--switch-interval", type=float, default=SWITCH_INTERVAL,
                        help="Python's thread switch interval during the run [s] (server, "
                             "client and simulated arm share this process and its GIL)")
    parser.add_argument("--breakdown", action="store_true",
                        help="time each step of every round trip (client and server)")
    parser.add_argument("--busy-poll", type=float, default=DEPLOYED_BUSY_POLL,
                        help=f"the server's busy-poll window after each message [s] (0: off, "
                             f"at most {BUSY_POLL_MAX:g}; default wambat arm-server's, "
                             f"{DEPLOYED_BUSY_POLL:g}; burns its core meanwhile)")
    parser.add_argument("--pin", type=count(0, 4095), nargs=2, default=None,
                        metavar=("NET", "CONTROL"),
                        help="the server's network and control threads on these CPUs")
    parser.add_argument("--server-switch-interval", type=float, default=None,
                        help="the server process's thread switch interval [s] (default: "
                             "wambat arm-server's)")


def _quantiles(seconds: list[float]) -> dict:
    ms = np.asarray(seconds, dtype=float) * 1e3
    return {"p50_ms": float(np.percentile(ms, 50)), "p99_ms": float(np.percentile(ms, 99)),
            "max_ms": float(ms.max()), "n": int(ms.size)}


def at_rest(client: ArmClient, timeout: float = 5.0) -> Motion:
    """Wait (bounded) until the arm's reference is at rest; a hold there, for a mirror."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        status = client.sync()
        if not np.any(status.velocity):
            return hold(status.arm_time, status.angle)
        time.sleep(0.05)
    raise StateError(f"the arm did not come to rest within {timeout:g} s")


CLIENT_STEPS = ("begin", "encoded", "sent", "answered")   # the client's stamps per round trip


def _send_stamped(client: ArmClient, segment: SwingSegment, stamps: list[int]) -> None:
    """`client.send` with its steps stamped (monotonic_ns): validated and encoded (the
    sequence and HMAC included), then handed to the socket."""
    message = client.message(segment)
    stamps.append(time.monotonic_ns())
    client.sock.sendall(message)
    stamps.append(time.monotonic_ns())


def _latency(arm: Arm, client: ArmClient, n: int, progress: bool,
             breakdown: bool = False) -> dict:
    """n request/answer round trips; the arm's own receive and decision times (host
    monotonic clock, in its status) against the client's send time. With `breakdown`, the
    client's steps per accepted segment too (`_latency`'s "client_steps": sequence, then
    CLIENT_STEPS [ns])."""
    planner = SwingStream(arm, HOME, AWAY, motion=at_rest(client))
    transport, execution, round_trip, refused = [], [], [], 0
    steps: list[list[int]] = []
    for i in range(n):
        segment = planner.next(client.arm_time())
        stamps = [time.monotonic_ns()]
        t0 = time.monotonic()
        if breakdown:
            _send_stamped(client, segment, stamps)
        else:
            client.send(segment)
        status = client.receive()
        stamps.append(time.monotonic_ns())
        round_trip.append(time.monotonic() - t0)
        if status.verdict is Verdict.ACCEPTED:
            planner.accepted(segment)
            transport.append(status.received - t0)
            execution.append(status.decided - t0)
            if breakdown:
                steps.append([client.sequence, *stamps])
        else:
            refused += 1
        if progress and i % 100 == 0:
            say(f"\rlink latency {i}/{n}", end="")
    out: dict = {"transport": _quantiles(transport), "send_to_execution": _quantiles(execution),
                 "check": _quantiles(list(np.subtract(execution, transport, dtype=float))),
                 "round_trip": _quantiles(round_trip), "refused": refused}
    e = out["send_to_execution"]
    out["meets_p50"] = e["p50_ms"] * 1e-3 <= TARGET_P50_S
    out["meets_p99"] = e["p99_ms"] * 1e-3 < TARGET_P99_S
    if breakdown:
        out["client_steps"] = steps
    return out


# (name, from, to): the intervals of a round trip; "c:" the client's stamps, else `Step`s
INTERVALS = (("client_validate_encode", "c:begin", "c:encoded"),
             ("client_send", "c:encoded", "c:sent"),
             ("wake_up", "c:sent", "WOKE"), ("recv", "WOKE", "RECEIVED"),
             ("framing", "RECEIVED", "FRAMED"), ("hmac", "FRAMED", "VERIFIED"),
             ("replay_check", "VERIFIED", "SEQUENCED"), ("parse_and_check", "SEQUENCED",
                                                          "CHECKED"),
             ("install", "CHECKED", "INSTALLED"), ("ack", "INSTALLED", "ACKED"),
             ("ack_to_client", "ACKED", "c:answered"),
             ("send_to_execution", "c:begin", "INSTALLED"))


def breakdown(client_steps: list[list[int]], server_rows: np.ndarray) -> dict:
    """Per interval of INTERVALS, p50/p99/max [µs] over the round trips both sides
    recorded (matched by sequence)."""
    rows = {int(r[0]): r[1:] for r in np.asarray(server_rows, dtype=np.int64)}
    times: dict[str, list[float]] = {name: [] for name, _, _ in INTERVALS}
    for sequence, *stamps in client_steps:
        server = rows.get(int(sequence))
        if server is None:
            continue

        def at(name: str, server=server, stamps=stamps) -> int:
            if name.startswith("c:"):
                return stamps[CLIENT_STEPS.index(name[2:])]
            return int(server[Step[name]])
        for name, a, b in INTERVALS:
            times[name].append((at(b) - at(a)) / 1e3)
    out: dict = {"n": len(times["wake_up"])}
    for name, values in times.items():
        v = np.asarray(values, dtype=float)
        out[name] = ({"p50_us": float(np.percentile(v, 50)), "p99_us": float(np.percentile(v, 99)),
                      "max_us": float(v.max())} if v.size else None)
    return out


def stream(arm: Arm, client: ArmClient, seconds: float, rate: float,
           lead: float = LEAD, min_lead: float = MIN_LEAD) -> dict:
    """Stream segments at `rate` Hz for `seconds` in real time without waiting for answers
    (read as they arrive), each planned from t_a = now + lead [s] and sent only if its t_a
    still lies `min_lead` ahead of the arm's clock as it leaves (`ArmClient.send_planned`:
    a stale plan is re-planned from the current clock and counted, never sent). As a planner
    must, the stand-in plans from what the arm runs: after a refusal it re-plans from the
    last accepted segment (kept apart from the segments in flight, which are dropped as they
    are answered). Counts from the arm's signed answers (each carries the sequence of
    the segment the arm runs): sent, answered (each message gets a signed answer), accepted,
    refused (by verdict), lost (sent but never run: refused or unanswered), reordered,
    replanned_stale and skipped_stale, and the client's collector pauses during the stream.

    Before the first send the client's objects are frozen out of the collector
    (`realtime.quiet_collector`): a full collection of the whole process stopped the client
    for 70-170 ms of CPU about once a minute, and the segment planned meanwhile reached the
    arm late (docs/arm-link.md). The bookkeeping holds ints and the segments in flight."""
    planner = SwingStream(arm, HOME, AWAY, motion=at_rest(client), lead=lead)
    rest = planner.motion
    planner.next(client.arm_time())                 # warm: every code path of a cycle
    period = 1.0 / rate
    in_flight: collections.deque[tuple[int, SwingSegment]] = collections.deque()
    running: list[SwingSegment] = []              # the last segment the arm accepted
    sequences: list[int] = []                     # ints: nothing the collector must trace
    verdicts: list[int] = []
    runs: list[int] = []                          # the sequence the arm runs, per answer
    stale_before = (client.replanned_stale, client.skipped_stale)
    faults_before = _faults()

    def record(acknowledged: int, status: Status) -> None:
        """One answer (they come in order, one per segment: `acknowledged` is its
        segment's sequence); a refusal puts the mirror back on the arm's running segment."""
        while in_flight and in_flight[0][0] <= acknowledged:
            sequence, segment = in_flight.popleft()
            if sequence == acknowledged and status.verdict is Verdict.ACCEPTED:
                running[:] = [segment]
        verdicts.append(int(status.verdict))
        runs.append(status.segment)
        if status.verdict is not Verdict.ACCEPTED:
            planner.motion = running[0].motion() if running else rest

    quiet_collector()
    with GcPauses() as pauses:
        start = time.monotonic()
        k = 0
        while (now := time.monotonic()) - start < seconds:
            planned = client.send_planned(planner.next, min_lead)
            if planned is not None:
                in_flight.append(planned)
                sequences.append(planned[0])
                planner.accepted(planned[1])          # assumed until an answer says otherwise
            for acknowledged, status in client.poll():
                record(acknowledged, status)
            k += 1
            delay = start + k * period - time.monotonic()
            if delay > 0.0:
                time.sleep(delay)
        while len(verdicts) < len(sequences):
            status = client.receive()
            record(client.acknowledged, status)
    ok = int(Verdict.ACCEPTED)
    accepted = [seq for verdict, seq in zip(verdicts, runs, strict=True) if verdict == ok]
    refused = Counter(Verdict(v).name for v in verdicts if v != ok)
    lost = len(set(sequences) - set(accepted))
    reordered = int(np.sum(np.diff(accepted) <= 0)) if len(accepted) > 1 else 0
    return {"seconds": seconds, "rate_hz": rate, "lead_s": lead, "min_lead_s": min_lead,
            "cycles": k, "sent": len(sequences), "answered": len(verdicts),
            "accepted": len(accepted), "refused": dict(refused), "lost": lost,
            "reordered": reordered,
            "replanned_stale": client.replanned_stale - stale_before[0],
            "skipped_stale": client.skipped_stale - stale_before[1],
            "all_sent_ran_in_order": lost == 0 and reordered == 0,
            "client_gc": pauses.summary(), "client_page_faults": _faults(faults_before),
            "elapsed_s": now - start}


def _faults(since: tuple[int, int] = (0, 0)) -> tuple[int, int]:
    """(major, minor) page faults of this process since `since`."""
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_majflt - since[0], usage.ru_minflt - since[1]


def run(args: argparse.Namespace, progress_enabled: bool) -> dict:
    arm = load_arm()
    prior_switch = sys.getswitchinterval()
    sys.setswitchinterval(float(args.switch_interval))
    try:
        return _run(arm, args, progress_enabled)
    finally:
        sys.setswitchinterval(prior_switch)


def simulated_stream(arm: Arm, seconds: float, rate: float, key: bytes = BENCH_KEY) -> dict:
    """Streaming in simulated time, faster than real time and without sockets: the planner
    stand-in's segments at `rate` Hz through encode/decode into an `Executor`, whose
    reference is read at every 500 Hz tick for `seconds` of arm time. Counts and the
    reference's extremes against the limits (angle range, |velocity|) per joint."""
    limits = SafetyLimits.from_arm(arm)
    executor = Executor(arm, limits, np.asarray(HOME))
    planner = SwingStream(arm, HOME, AWAY, motion=hold(0.0, np.asarray(HOME)))
    ticks = int(round(seconds / CONTROL_PERIOD))
    every = max(1, int(round(1.0 / (rate * CONTROL_PERIOD))))
    refused: Counter = Counter()
    accepted: list[int] = []
    reference = np.empty((ticks, 2, 2))
    for k in range(ticks):
        t = k * CONTROL_PERIOD
        if k % every == 0:
            decoded = decode(key, encode(key, k + 1, planner.next(t)))
            assert isinstance(decoded, Decoded) and isinstance(decoded.content, SwingSegment)
            result = executor.submit(decoded.content, t + CONTROL_PERIOD)
            if result.ok:
                planner.accepted(decoded.content)
                accepted.append(decoded.sequence)
            else:
                refused[result.verdict.name] += 1
        angle, velocity, _ = executor.reference(t)
        executor.prune(t)
        reference[k] = angle, velocity
    inside = all(lim.angle[0] <= reference[:, 0, j].min() <= reference[:, 0, j].max()
                 <= lim.angle[1] and np.abs(reference[:, 1, j]).max() <= lim.velocity[1]
                 for j, lim in enumerate(limits.joints))
    return {"arm_seconds": seconds, "rate_hz": rate, "ticks": ticks,
            "sent": len(accepted) + sum(refused.values()), "accepted": len(accepted),
            "refused": dict(refused),
            "reordered": int(np.sum(np.diff(accepted) <= 0)) if len(accepted) > 1 else 0,
            "reference_within_limits": bool(inside),
            "swing_rad": np.ptp(reference[:, 0], axis=0).tolist(),
            "_reference": reference}


def parse_and_check(arm: Arm, n: int, key: bytes = BENCH_KEY) -> dict:
    """CPU time [µs] of the arm side's work on n segments of the planner stand-in, one every
    10 ms of arm time (no sockets, no threads): the reference path, `decode` then
    `Executor.submit` ("decode", "submit", "decode_and_submit"), and the server's fast path,
    `authenticate` then `Executor.submit_message` on the bytes ("fast": "authenticate",
    "submit_message", "total"), each on its own executor."""
    planner = SwingStream(arm, HOME, AWAY, motion=hold(0.0, np.asarray(HOME)))
    messages = []
    for k in range(n):
        t = k * 0.01
        segment = planner.next(t)
        planner.accepted(segment)
        messages.append((t, encode(key, k + 1, segment)))
    clock = time.thread_time_ns
    empty = [-clock() + clock() for _ in range(200)]

    def us(values) -> dict:
        v = np.asarray(values, float) / 1e3
        return {"p50_us": float(np.percentile(v, 50)), "p99_us": float(np.percentile(v, 99)),
                "max_us": float(v.max())}

    limits = SafetyLimits.from_arm(arm)
    executor = Executor(arm, limits, np.asarray(HOME))
    decode_ns, submit_ns, refused = [], [], 0
    for t, message in messages:
        a = clock()
        decoded = decode(key, message)
        b = clock()
        assert isinstance(decoded, Decoded) and isinstance(decoded.content, SwingSegment)
        refused += not executor.submit(decoded.content, t + CONTROL_PERIOD).ok
        c = clock()
        executor.prune(t)
        decode_ns.append(b - a)
        submit_ns.append(c - b)
    fast = Executor(arm, limits, np.asarray(HOME))
    auth_ns, fast_ns, fast_refused = [], [], 0
    for t, message in messages:
        array = np.frombuffer(bytearray(message), dtype=np.uint8)
        a = clock()
        refusal = authenticate(key, array.data)
        b = clock()
        assert refusal is None
        fast_refused += not fast.submit_message(array, 0, t + CONTROL_PERIOD).ok
        c = clock()
        fast.prune(t)
        auth_ns.append(b - a)
        fast_ns.append(c - b)
    return {"n": n, "refused": refused, "decode": us(decode_ns), "submit": us(submit_ns),
            "decode_and_submit": us(np.add(decode_ns, submit_ns)),
            "fast": {"refused": fast_refused, "authenticate": us(auth_ns),
                     "submit_message": us(fast_ns), "total": us(np.add(auth_ns, fast_ns))},
            "clock_cost_us": float(np.median(empty)) / 1e3}


def _measure(arm: Arm, address, args: argparse.Namespace, progress: bool) -> dict:
    out: dict = {}
    with ArmClient(address, BENCH_KEY) as client:
        out["latency"] = _latency(arm, client, int(args.segments), progress,
                                  bool(args.breakdown))
    if args.stream_seconds > 0.0:
        with ArmClient(address, BENCH_KEY) as client:
            out["stream"] = stream(arm, client, float(args.stream_seconds), float(args.rate),
                                   float(args.lead), float(args.min_lead))
    return out


def host_steal_seconds() -> float:
    """CPU time the hypervisor took from this machine's CPUs so far (the "steal" column of
    /proc/stat, all CPUs) [s]; NaN where the system does not say."""
    try:
        with open("/proc/stat") as f:
            fields = f.readline().split()
        return int(fields[8]) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return float("nan")


def host_file_refaults() -> int:
    """File pages this machine read back after evicting them, so far (/proc/vmstat
    `workingset_refault_file`; -1 where the system does not say)."""
    try:
        with open("/proc/vmstat") as f:
            for line in f:
                name, value = line.split()
                if name == "workingset_refault_file":
                    return int(value)
    except (OSError, ValueError):
        pass
    return -1


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _in_process(arm: Arm, args: argparse.Namespace, progress: bool) -> dict:
    from wambat.sim.link_backend import SimulatedWam

    with ArmServer(arm, SimulatedWam(arm, angle=HOME), BENCH_KEY, watchdog=1.0,
                   realtime=int(args.realtime), trace=_trace_capacity(args),
                   busy_poll=float(args.busy_poll),
                   pin=tuple(args.pin) if args.pin else None) as server:
        out = _measure(arm, server.address, args, progress)
    s = server.stats
    out["server"] = {"ticks": s.ticks, "late_ticks": s.late_ticks,
                     "refused": {v.name: n for v, n in s.refused.items()}}
    out["_trace"] = server.trace_rows()
    return out


def _trace_capacity(args: argparse.Namespace) -> int:
    return int(args.segments) + 10 if args.breakdown else 0


def _own_process(arm: Arm, args: argparse.Namespace, progress: bool) -> dict:
    """`wambat arm-server` in a child process (as deployed); its counters from its --json."""
    port = _free_port()
    env = dict(os.environ, WAMBAT_LINK_KEY=BENCH_KEY.decode())
    cmd = [sys.executable, "-m", "wambat.cli", "arm-server", "--port", str(port), "--json",
           "--quiet", "--watchdog", "1.0", "--start-pose", *map(str, HOME),
           "--realtime", str(int(args.realtime)), "--trace", str(_trace_capacity(args)),
           "--busy-poll", repr(float(args.busy_poll))]
    if args.lock_memory:
        cmd.append("--lock-memory")
    if args.pin:
        cmd += ["--pin", *map(str, args.pin)]
    if args.server_switch_interval is not None:
        cmd += ["--switch-interval", repr(float(args.server_switch_interval))]
    errors = tempfile.TemporaryFile(mode="w+")              # the child's stderr, if needed
    # the child must act on the SIGINT that stops it: a bench started as a background job
    # has SIGINT ignored, which exec passes on, and the server then never stopped (killed
    # after SERVER_STOP_TIMEOUT, its counters lost); a handler here is reset to the default
    # by exec, so the child's Python installs its KeyboardInterrupt
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        child = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=errors, text=True)
    finally:
        signal.signal(signal.SIGINT, previous)
    try:
        deadline = time.monotonic() + SERVER_START_TIMEOUT
        while True:
            try:
                socket.create_connection(("127.0.0.1", port), timeout=1.0).close()
                break
            except OSError:
                if time.monotonic() > deadline or child.poll() is not None:
                    raise StateError(f"wambat arm-server did not listen on port {port} "
                                     f"within {SERVER_START_TIMEOUT:g} s") from None
                time.sleep(0.1)
        out = _measure(arm, ("127.0.0.1", port), args, progress)
    finally:
        child.send_signal(signal.SIGINT)
        try:
            stdout, _ = child.communicate(timeout=SERVER_STOP_TIMEOUT)
        except subprocess.TimeoutExpired:
            child.kill()
            stdout, _ = child.communicate()
    counters = json.loads(stdout) if stdout.strip() else {}
    if not counters:                        # say why the server's counters are missing
        errors.seek(0)
        counters["error"] = f"exit status {child.returncode}: {errors.read()[-500:]}"
    errors.close()
    out["server"] = {k: counters.get(k) for k in ("ticks", "late_ticks", "refused",
                                                  "watchdog_stops", "dropped_replies",
                                                  "realtime_threads", "switch_interval_s",
                                                  "check_disagreements", "memory_locked",
                                                  "gc", "page_faults", "error")}
    out["_trace"] = np.asarray(counters.get("trace", []), dtype=np.int64).reshape(-1, 1 + len(Step))
    return out


MODES = {"process": _own_process, "thread": _in_process}


def _run(arm: Arm, args: argparse.Namespace, progress_enabled: bool) -> dict:
    if args.server not in MODES:
        raise InputError(f"--server {args.server!r} is unknown; valid: {', '.join(MODES)}")
    for name in ("realtime", "client_realtime"):
        value = getattr(args, name)
        if value is not None and not 0 <= int(value) <= FIFO_MAX:
            raise InputError(f"--{name.replace('_', '-')} {value!r} must lie in [0, {FIFO_MAX}]")
    if not (math.isfinite(float(args.min_lead)) and float(args.min_lead) >= 0.0):
        raise InputError(f"--min-lead {args.min_lead!r} must be a finite number >= 0 [s]")
    if not 0.0 <= float(args.busy_poll) <= BUSY_POLL_MAX:
        raise InputError(f"--busy-poll {args.busy_poll!r} must lie in [0, {BUSY_POLL_MAX:g}] [s]")
    out: dict = {"server_mode": args.server, "switch_interval_s": float(args.switch_interval),
                 "server_busy_poll_s": float(args.busy_poll),
                 "message_bytes": {k.name.lower(): v for k, v in SIZES.items()},
                 "segment_fits_paper_packet": SIZES[Kind.SEGMENT] <= PAPER_PACKET_BYTES,
                 "targets": {"p50_ms": TARGET_P50_S * 1e3, "p99_ms": TARGET_P99_S * 1e3,
                             "bytes": PAPER_PACKET_BYTES},
                 "load_average_before": list(os.getloadavg())}
    steal, refaults = host_steal_seconds(), host_file_refaults()
    out["parse_and_check"] = parse_and_check(arm, max(int(args.segments), 1))
    client_priority = int(args.realtime if args.client_realtime is None
                          else args.client_realtime)
    state = enter_realtime(client_priority, bool(args.lock_memory))
    out["client_realtime"] = {"priority": client_priority, "fifo": state.fifo,
                              "memory_locked": state.memory_locked,
                              "collector_frozen": state.collector_frozen}
    out.update(MODES[args.server](arm, args, progress_enabled))
    trace = out.pop("_trace")
    steps = out["latency"].pop("client_steps", None)
    if steps is not None:
        out["breakdown"] = breakdown(steps, trace)
    out["load_average_after"] = list(os.getloadavg())
    out["host_steal_s"] = host_steal_seconds() - steal     # during the run, all CPUs
    out["host_file_refaults"] = host_file_refaults() - refaults
    if args.simulated_seconds > 0.0:
        started = time.monotonic()
        sim = simulated_stream(arm, float(args.simulated_seconds), float(args.rate))
        sim.pop("_reference")
        out["simulated_stream"] = {**sim, "wall_s": time.monotonic() - started}
    return out
