"""The planner's side of the link: sends each cycle's swing to the arm server.

`ArmClient` connects over TCP, learns the arm's clock and last accepted sequence from a
heartbeat's signed `Status`, and sends `SwingSegment`s (eq. (59)'s quartic of both joints
from t_a, with t* and the follow-through) with strictly increasing sequence numbers. It can
send without waiting (the server answers every message; `receive` reads the answers) or
`request` and wait for the verdict. All waits are bounded by `timeout`.

A client is honest about time the way a real planner must be: `send_planned` plans a segment
from the arm's clock now and, if the planning took so long that its t_a has come closer than
`min_lead` to the arm's clock when it would leave, does not send it: it re-plans from the
current clock (counted in `replanned_stale`; after `attempts` stale plans in a row the
cycle sends nothing, counted in `skipped_stale`). The arm's own timing check (t_a not before
its next tick) stays as it is; this keeps a late plan from reaching it.
"""

from __future__ import annotations

import math
import socket
import time
from collections.abc import Callable

import numpy as np

from wambat.errors import InputError, StateError
from wambat.link.protocol import (
    HEADER,
    SIZES,
    Decoded,
    Heartbeat,
    Kind,
    SimRequest,
    SimState,
    Status,
    Verdict,
    check_key,
    decode,
    encode,
    frame_length,
)
from wambat.link.segment import SwingSegment
from wambat.model.arm.drives import CONTROL_PERIOD

__all__ = ["ArmClient", "parse_address", "segment_from_plan", "segment_with_follow_through"]

DEFAULT_TIMEOUT = 1.0   # [s] longest wait for a reply
MIN_LEAD = 2 * CONTROL_PERIOD   # [s] least t_a − arm clock at the send: the arm's next tick
                                # may be one period away, and the bytes must get there first
STALE_ATTEMPTS = 3      # plans tried per cycle before the cycle sends nothing
SYNC_ROUNDS = 5         # heartbeat round trips of a clock synchronization


def parse_address(url: str) -> tuple[str, int]:
    """("host", port) from "tcp://HOST:PORT" (InputError otherwise)."""
    prefix = "tcp://"
    host, _, port = url[len(prefix):].rpartition(":") if url.startswith(prefix) else ("", "", "")
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise InputError(f"arm address {url!r} must look like tcp://127.0.0.1:PORT")
    return host, int(port)


def segment_from_plan(trajectory, follow_through: float) -> SwingSegment:
    """The `SwingSegment` of a planned swing: `trajectory` has `t_start` (t_a), `t_end` (t*)
    and two quartic joints with `.coefficients` (5,) (the planner's `ArmTrajectory` of the
    quartic generator, eq. (59)); follow_through: T_f [s]. Generators without coefficients
    (ruckig, the MPC) cannot be carried by this message: InputError naming the generator."""
    joints = getattr(trajectory, "joints", ())
    coefficients = [getattr(j, "coefficients", None) for j in joints]
    if len(joints) != 2 or any(c is None or np.shape(c) != (5,) for c in coefficients):
        name = getattr(trajectory, "generator", type(trajectory).__name__)
        raise InputError(f"trajectory of generator {name!r} has no quartic coefficients "
                         "(5,) per joint: only the quartic (59) can be streamed")
    return SwingSegment(trajectory.t_start, trajectory.t_end, follow_through,
                        np.stack([np.asarray(c, dtype=float) for c in coefficients])).validated()


def segment_with_follow_through(trajectory) -> SwingSegment:
    """The plan's segment (`segment_from_plan`) with T_f the duration of the arm's
    follow-through law from the swing's state at t* (`wambat.trajectory.follow_through`, the
    stop `SwingSegment.motion` runs): the arm is at rest exactly when that stop ends (one
    control period when the swing already ends at rest, as T_f must be > 0). Whether the
    stop keeps within the limits and the joint stops is the arm's check to make."""
    segment = segment_from_plan(trajectory, CONTROL_PERIOD)
    stop = max(j.duration for j in segment.stops())
    if not stop > 0.0:
        return segment
    return SwingSegment(segment.t_a, segment.t_star, stop, segment.coefficients).validated()


def _plausible(segment: SwingSegment) -> bool:
    """`segment.validated()`'s conditions in Python floats (the per-send check, cheaply)."""
    times = (segment.t_a, segment.t_star, segment.follow_through)
    return (all(map(math.isfinite, (*times, *segment.coefficients.ravel().tolist())))
            and segment.t_star > segment.t_a and segment.follow_through > 0.0)


class ArmClient:
    """A connection to an `ArmServer`. Use as a context manager.

    address: (host, port); key: the shared key; timeout: longest wait for a reply [s].
    """

    def __init__(self, address: tuple[str, int], key: bytes, timeout: float = DEFAULT_TIMEOUT):
        self.key = check_key(key)
        self.timeout = float(timeout)
        self.sock = socket.create_connection(address, timeout=self.timeout)
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.sequence = 0
        self._buffer = bytearray()
        self.offset = 0.0            # arm time − local monotonic time [s]
        self.last_status: Status | None = None
        self.acknowledged = -1       # the sequence field of the last status: last accepted
        self.replanned_stale = 0     # plans not sent: t_a too close when they would leave
        self.skipped_stale = 0       # cycles whose every plan was stale: nothing sent
        self.sync()

    def __enter__(self) -> ArmClient:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        self.sock.close()

    def arm_time(self) -> float:
        """The arm's clock now, from the last `sync` [s]."""
        return time.monotonic() + self.offset

    def sync(self, rounds: int = SYNC_ROUNDS) -> Status:
        """Heartbeat round trips: the arm's clock offset from the quickest of `rounds` (its
        error is at most half that round trip) and, after a REPLAY, the sequence."""
        best, status = float("inf"), None
        for _ in range(rounds + 1):
            sent = time.monotonic()
            status = self.request(Heartbeat(sent))
            back = time.monotonic()
            if status.verdict is Verdict.REPLAY:
                continue                         # `receive` moved the sequence on
            if status.verdict is not Verdict.ACCEPTED:
                break
            if back - sent < best:
                best = back - sent
                self.offset = status.arm_time - 0.5 * (sent + back)
        if best == float("inf") or status is None:
            raise StateError("the arm refused the heartbeat: "
                             f"{status.verdict.name if status else 'no answer'}")
        return status

    def send(self, content: SwingSegment | Heartbeat | SimRequest) -> int:
        """Send without waiting; returns the message's sequence number. A segment that is
        not finite or not t_a < t*, T_f > 0 raises `SwingSegment.validated`'s InputError."""
        self.sock.sendall(self.message(content))
        return self.sequence

    def send_planned(self, plan: Callable[[float], SwingSegment], min_lead: float = MIN_LEAD,
                     attempts: int = STALE_ATTEMPTS) -> tuple[int, SwingSegment] | None:
        """Plan from the arm's clock now (`plan(arm_time) -> SwingSegment`) and send the
        segment if its t_a still lies at least `min_lead` [s] ahead of the arm's clock as it
        leaves; else re-plan from the current clock (`replanned_stale` += 1), at most
        `attempts` plans. Returns (sequence, segment) as sent, or None when every plan was
        stale (`skipped_stale` += 1: nothing sent this cycle)."""
        if not (math.isfinite(min_lead) and min_lead >= 0.0):
            raise InputError(f"min_lead = {min_lead!r} must be a finite number >= 0 [s]")
        if not (isinstance(attempts, int) and attempts >= 1):
            raise InputError(f"attempts = {attempts!r} must be an integer >= 1")
        for _ in range(attempts):
            segment = plan(self.arm_time())
            if segment.t_a - self.arm_time() >= min_lead:
                return self.send(segment), segment
            self.replanned_stale += 1
        self.skipped_stale += 1
        return None

    def message(self, content: SwingSegment | Heartbeat | SimRequest) -> bytes:
        """The next message's bytes (the sequence moves on): what `send` sends."""
        if isinstance(content, SwingSegment) and not _plausible(content):
            content.validated()                          # raises, naming the values
        self.sequence += 1
        return encode(self.key, self.sequence, content)

    def _complete(self) -> bytes | None:
        """One whole message from the buffer (removed from it), or None if incomplete."""
        if len(self._buffer) < HEADER.size:
            return None
        length = frame_length(bytes(self._buffer[:HEADER.size]))
        if isinstance(length, Verdict):
            raise StateError(f"the arm's reply has a bad header: {length.name}")
        if len(self._buffer) < length:
            return None
        message = bytes(self._buffer[:length])
        del self._buffer[:length]
        return message

    def receive_any(self) -> Decoded:
        """The next authenticated message from the arm (StateError if none within `timeout`
        or if it is refused)."""
        deadline = time.monotonic() + self.timeout
        message = self._complete()
        while message is None:
            remaining = deadline - time.monotonic()
            if remaining <= 0.0:
                raise StateError(f"no answer from the arm within {self.timeout:g} s")
            self.sock.settimeout(remaining)
            try:
                data = self.sock.recv(4096)
            except TimeoutError:
                continue
            if not data:
                raise StateError("the arm closed the connection")
            self._buffer += data
            message = self._complete()
        decoded = decode(self.key, message)
        if not isinstance(decoded, Decoded) or decoded.kind not in (Kind.STATUS,
                                                                     Kind.SIM_STATE):
            raise StateError(f"the arm's reply was refused: {decoded!r}"[:200])
        if decoded.kind is Kind.STATUS:
            assert isinstance(decoded.content, Status)
            if decoded.content.verdict is Verdict.REPLAY:
                self.sequence = max(self.sequence, decoded.sequence)
            self.last_status = decoded.content
        self.acknowledged = decoded.sequence
        return decoded

    def receive(self) -> Status:
        """The next status from the arm (StateError if none within `timeout`)."""
        decoded = self.receive_any()
        if not isinstance(decoded.content, Status):
            raise StateError(f"expected a status from the arm, got {decoded.kind.name}")
        return decoded.content

    def simulate(self, request: SimRequest) -> SimState:
        """A simulation request (a server on the simulated clock) and the arm's state after
        it; StateError naming the verdict if the arm refused the message itself."""
        self.send(request)
        decoded = self.receive_any()
        if isinstance(decoded.content, Status):
            raise StateError(f"the arm refused the {request.op.name} request: "
                             f"{decoded.content.verdict.name}")
        assert isinstance(decoded.content, SimState)
        return decoded.content

    def poll(self) -> list[tuple[int, Status]]:
        """The statuses that have arrived, without waiting, each with its sequence field
        (the last sequence the arm had accepted when it answered)."""
        self.sock.setblocking(False)
        try:
            while True:
                data = self.sock.recv(65536)
                if not data:
                    break
                self._buffer += data
        except (BlockingIOError, InterruptedError):
            pass
        finally:
            self.sock.settimeout(self.timeout)
        out = []
        while len(self._buffer) >= SIZES[Kind.STATUS]:
            status = self.receive()
            out.append((self.acknowledged, status))
        return out

    def request(self, content: SwingSegment | Heartbeat) -> Status:
        """Send and wait for the arm's verdict on it."""
        self.send(content)
        return self.receive()

