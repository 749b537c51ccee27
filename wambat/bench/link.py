"""`wambat bench link`: the arm link's latency, message size and real-time streaming.

Starts an `ArmServer` with the simulated WAM on 127.0.0.1 in this process and a client that
replans a swing each cycle (`SwingStream`: alternating swings between two poses, each segment
the quartic (59) from the arm's reference at t_a to the phase's terminal state, as a planner
does). Reports, over `--segments` request/answer round trips:

- transport: client's send → the server has the whole message (perf_counter_ns, one clock);
- send-to-execution: client's send → the segment is checked and installed as the motion the
  next 500 Hz tick runs from its t_a;
- round trip: send → the client has the signed verdict;

each as p50, p99, max [ms], against the targets p50 ≤ 0.25 ms (the paper's transmission,
Appendix G) and p99 < 1 ms; the segment message's size against the paper's 147 bytes; and,
with `--stream-seconds S`, S seconds of streaming at `--rate` Hz without waiting for answers:
segments sent, accepted, refused, lost or reordered, and the control loop's late ticks.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from wambat.errors import StateError
from wambat.link.client import ArmClient
from wambat.link.protocol import SIZES, Kind, Verdict
from wambat.link.safety import SafetyLimits, check_motion
from wambat.link.segment import Motion, SwingSegment, hold
from wambat.link.server import ArmServer
from wambat.model.arm import Arm, load_arm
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
    parser.add_argument("--switch-interval", type=float, default=SWITCH_INTERVAL,
                        help="Python's thread switch interval during the run [s] (server, "
                             "client and simulated arm share this process and its GIL)")


def _quantiles(ns: list[int]) -> dict:
    ms = np.asarray(ns, dtype=float) * 1e-6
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


def _latency(server: ArmServer, client: ArmClient, n: int, progress: bool) -> dict:
    planner = SwingStream(server.executor.arm, HOME, AWAY, motion=at_rest(client))
    sent, answered, refused = {}, {}, 0
    for i in range(n):
        segment = planner.next(client.arm_time())
        t0 = time.perf_counter_ns()
        seq = client.send(segment)
        status = client.receive()
        answered[seq] = time.perf_counter_ns() - t0
        sent[seq] = t0
        if status.verdict is Verdict.ACCEPTED:
            planner.accepted(segment)
        else:
            refused += 1
        if progress and i % 100 == 0:
            print(f"\rlink latency {i}/{n}", end="", file=sys.stderr)
    with server.lock:
        installs = [row for row in server.stats.installs if row[0] in sent]
    transport = [received - sent[seq] for seq, received, _ in installs]
    execution = [installed - sent[seq] for seq, _, installed in installs]
    check = [installed - received for _, received, installed in installs]
    out: dict = {"transport": _quantiles(transport), "send_to_execution": _quantiles(execution),
           "check": _quantiles(check), "round_trip": _quantiles(list(answered.values())),
           "refused": refused}
    e = out["send_to_execution"]
    out["meets_p50"] = e["p50_ms"] * 1e-3 <= TARGET_P50_S
    out["meets_p99"] = e["p99_ms"] * 1e-3 < TARGET_P99_S
    return out


def stream(server: ArmServer, client: ArmClient, seconds: float, rate: float,
           lead: float = LEAD) -> dict:
    """Stream segments at `rate` Hz for `seconds` in real time without waiting for answers,
    each from t_a = now + lead [s]; returns sent/accepted/refused/lost/reordered counts."""
    planner = SwingStream(server.executor.arm, HOME, AWAY, motion=at_rest(client),
                          lead=lead)
    period = 1.0 / rate
    start = time.monotonic()
    sent: list[int] = []
    with server.lock:
        before = len(server.stats.accepted_sequences)
        late_before = server.stats.late_ticks
    k = 0
    while (now := time.monotonic()) - start < seconds:
        segment = planner.next(client.arm_time())
        sent.append(client.send(segment))
        planner.accepted(segment)          # a refusal shows as a gap in the accepted sequences
        k += 1
        delay = start + k * period - time.monotonic()
        if delay > 0.0:
            time.sleep(delay)
    answers = [client.receive() for _ in sent]   # each message's verdict, in order
    with server.lock:
        accepted = list(server.stats.accepted_sequences[before:])
        late = server.stats.late_ticks - late_before
        ticks = server.stats.ticks
    verdicts = [a.verdict for a in answers]
    return {"seconds": seconds, "rate_hz": rate, "sent": len(sent), "accepted": len(accepted),
            "refused": sum(v is not Verdict.ACCEPTED for v in verdicts),
            "lost": len(set(sent) - set(accepted)),
            "reordered": int(np.sum(np.diff(accepted) <= 0)) if len(accepted) > 1 else 0,
            "late_ticks": late, "ticks": ticks, "elapsed_s": now - start}


def run(args: argparse.Namespace, progress_enabled: bool) -> dict:
    arm = load_arm()
    prior_switch = sys.getswitchinterval()
    sys.setswitchinterval(float(args.switch_interval))
    try:
        return _run(arm, args, progress_enabled)
    finally:
        sys.setswitchinterval(prior_switch)


def _run(arm: Arm, args: argparse.Namespace, progress_enabled: bool) -> dict:
    from wambat.sim.link_backend import SimulatedWam

    out: dict = {"switch_interval_s": float(args.switch_interval),
                 "message_bytes": {k.name.lower(): v for k, v in SIZES.items()},
                 "segment_fits_paper_packet": SIZES[Kind.SEGMENT] <= PAPER_PACKET_BYTES,
                 "targets": {"p50_ms": TARGET_P50_S * 1e3, "p99_ms": TARGET_P99_S * 1e3,
                             "bytes": PAPER_PACKET_BYTES}}
    with ArmServer(arm, SimulatedWam(arm, angle=HOME), BENCH_KEY, watchdog=1.0) as server:
        with ArmClient(server.address, BENCH_KEY) as client:
            out["latency"] = _latency(server, client, int(args.segments), progress_enabled)
        if args.stream_seconds > 0.0:
            with ArmClient(server.address, BENCH_KEY) as client:
                out["stream"] = stream(server, client, float(args.stream_seconds),
                                       float(args.rate), float(args.lead))
        out["server"] = {"ticks": server.stats.ticks, "late_ticks": server.stats.late_ticks,
                         "refused": {v.name: n for v, n in server.stats.refused.items()}}
    return out
