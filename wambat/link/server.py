"""The arm server: receives segments over TCP, checks them, runs them at 500 Hz, guards the arm.

Two threads share an `Executor` under a lock:

- the control thread ticks every `backend.period` (2 ms) on the arm's clock (seconds since the
  server started), feeds the watchdog and commands `backend` with the reference;
- the network thread serves one client at a time on `host:port` (127.0.0.1 unless told
  otherwise): it frames, authenticates (`wambat.link.protocol`) and sequences each message,
  hands segments to the executor's checks (`wambat.link.safety`) and answers each message
  with a signed `Status`.

On the simulated clock (`clock="simulated"`, a `SimulatedBackend`; `wambat.link.simclock`)
there is no control thread: the client's authenticated TICK requests advance the arm one
period each on the episode's clock and return its state, so a closed-loop episode streamed
over the link runs the same numbers as in process; segments are checked exactly as on the
wall clock, "now" being the next simulated tick. Ticks come from the client, so they keep
the watchdog fed; a disconnect still stops the arm (from its next tick).

The watchdog: when the plan is moving and no authentic message came for `watchdog` seconds
(default 0.3 s, as Barrett's `wam_node`; checked by the control thread each tick), or the
client disconnected (acted on at once by the network thread, before it serves another
client), the executor's `stop` replaces the rest of the plan with the follow-through law's
stop to rest, checked whole (`Executor.stop`). Every refusal — framing,
truncation, size, tag, replay, any failed check — is counted per `Verdict` and logged on the
"wambat.link" logger (the first ten of each kind, then every power of ten); the server stays
up. Loops are bounded by the stop event and socket timeouts; replies never block (a client
that does not read loses them, counted in `dropped_replies`).
"""

from __future__ import annotations

import collections
import logging
import os
import selectors
import socket
import threading
import time
from dataclasses import dataclass, field

import numpy as np

from wambat.errors import InputError
from wambat.link.backend import ArmBackend, SimulatedBackend
from wambat.link.executor import Executor
from wambat.link.protocol import (
    HEADER,
    Decoded,
    Heartbeat,
    Kind,
    SimOp,
    SimRequest,
    Status,
    Verdict,
    authenticate,
    check_key,
    encode,
    frame_length,
    parse,
)
from wambat.link.safety import DEFAULT_METHOD, METHODS, SafetyLimits, check_motion
from wambat.link.segment import SwingSegment, rest_motion
from wambat.link.segment_check import LITTLE_ENDIAN, warm_up
from wambat.link.simclock import SimulatedClock
from wambat.link.trace import Step, StepTrace

__all__ = ["CLOCKS", "DEFAULT_WATCHDOG", "DEPLOYED_BUSY_POLL", "ArmServer", "LinkStats"]

CLOCKS = ("wall", "simulated")   # the arm's clock: 500 Hz real time, or the client's ticks

DEFAULT_WATCHDOG = 0.3     # [s] stall before the arm is brought to rest (wam_node's 0.3 s)
PARTIAL_TIMEOUT = 0.1      # [s] a message begun but not completed in this time is truncated
POLL = 0.02                # [s] the network thread's longest wait
REALTIME_MAX = 49          # highest SCHED_FIFO priority asked for (below the kernel's threads)
INSTALL_LOG = 100_000      # accepted segments whose timings are kept
RECEIVE_BYTES = 65536      # the receive buffer, allocated once per connection
BUSY_POLL_MAX = 0.01       # [s] longest busy-poll window after a message
DEPLOYED_BUSY_POLL = 0.003  # [s] `wambat arm-server`'s default on the wall clock (the
                            # deployed arm owns a core; ArmServer's own default stays 0)
LOGGER = logging.getLogger("wambat.link")


@dataclass
class LinkStats:
    """Counters of a running server (read them under `ArmServer.lock`)."""

    refused: collections.Counter = field(default_factory=collections.Counter)  # Verdict → n
    accepted_segments: int = 0
    heartbeats: int = 0
    connections: int = 0
    disconnects: int = 0
    watchdog_stops: int = 0
    ticks: int = 0
    late_ticks: int = 0            # ticks that began more than one period late
    dropped_replies: int = 0
    realtime_threads: int = 0      # threads running under SCHED_FIFO
    faults: int = 0                # connections closed by an unexpected error (logged)
    accepted_sequences: list = field(default_factory=list)        # in order of acceptance
    installs: collections.deque = field(                          # (seq, received, installed)
        default_factory=lambda: collections.deque(maxlen=INSTALL_LOG))  # monotonic_ns

    @property
    def refused_total(self) -> int:
        return sum(self.refused.values())


class ArmServer:
    """The arm side of the link. Use as a context manager, or `start()` / `close()`.

    arm: `wambat.model.arm.Arm`; backend: an `ArmBackend`; key: shared key (≥ 16 bytes);
    port 0 picks a free one (see `address`); limits: default `SafetyLimits.from_arm(arm)`;
    clock: "wall" (a control thread at the backend's period) or "simulated" (the client's
    TICK requests; the backend must be a `SimulatedBackend`); realtime: SCHED_FIFO priority
    of the server's threads (0: the ordinary scheduler; where the process may not, it logs a
    warning and stays ordinary), as libbarrett's real-time loop runs, so that a segment is
    not kept waiting for a core by other work on the machine.

    Latency options (off by default): trace: keep the steps of the first `trace` segment
    messages (`wambat.link.trace`; `trace_rows()`); busy_poll: after each message the
    network thread retries its non-blocking socket for this long [s] (≤ BUSY_POLL_MAX)
    before waiting in select, so a message arriving meanwhile skips the kernel's wake-up —
    it burns the network thread's core (and takes the GIL between its syscalls) for that
    window after every message: at 500 Hz and busy_poll ≥ 2 ms, a whole core; pin: (network
    CPU, control CPU) each thread's `os.sched_setaffinity`; one CPU for both only without
    busy-polling (the spin would take the control thread's CPU).
    """

    def __init__(self, arm, backend: ArmBackend, key: bytes, host: str = "127.0.0.1",
                 port: int = 0, watchdog: float = DEFAULT_WATCHDOG,
                 limits: SafetyLimits | None = None, method: str = DEFAULT_METHOD,
                 clock: str = "wall", realtime: int = 0, trace: int = 0,
                 busy_poll: float = 0.0, pin: tuple[int, int] | None = None):
        self.key = check_key(key)
        if method not in METHODS:
            raise InputError(f"method = {method!r} is unknown; valid: {', '.join(METHODS)}")
        self.method = method
        if not 0.0 <= busy_poll <= BUSY_POLL_MAX:
            raise InputError(f"busy_poll = {busy_poll!r} must lie in [0, {BUSY_POLL_MAX}] [s]")
        self.busy_poll = float(busy_poll)
        cpus = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else []
        if pin is not None and (len(pin) != 2 or any(c not in cpus for c in pin)):
            raise InputError(f"pin = {pin!r} must be two CPUs of this process's {cpus}")
        if pin is not None and pin[0] == pin[1] and self.busy_poll > 0.0:
            # the spinning network thread would hold the control thread's only CPU for up to
            # busy_poll after every message (under SCHED_FIFO until the spin ends)
            raise InputError(f"pin = {pin!r} puts both threads on CPU {pin[0]} while busy_poll "
                             f"= {self.busy_poll!r} s: give two CPUs or busy_poll = 0")
        self.pin = pin
        self._trace = StepTrace(trace) if trace else None
        if not (isinstance(realtime, int) and 0 <= realtime <= REALTIME_MAX):
            raise InputError(f"realtime = {realtime!r} must be an integer in [0, {REALTIME_MAX}]")
        self.realtime = realtime
        if clock not in CLOCKS:
            raise InputError(f"clock = {clock!r} must be one of {', '.join(CLOCKS)}")
        if clock == "simulated" and not isinstance(backend, SimulatedBackend):
            raise InputError(f"clock 'simulated' needs a SimulatedBackend, not "
                             f"{type(backend).__name__}")
        if not watchdog > 0.0:
            raise InputError(f"watchdog = {watchdog!r} must be > 0 [s]")
        self.backend = backend
        self.watchdog = float(watchdog)
        self.period = float(backend.period)
        limits = limits if limits is not None else SafetyLimits.from_arm(arm)
        angle = backend.read().angle
        self._executor = Executor(arm, limits, angle, 0.0, method)
        self._simclock = (SimulatedClock(arm, backend, limits, method)   # type: ignore[arg-type]
                          if clock == "simulated" else None)
        check_motion(arm, rest_motion(0.0, angle, np.full(2, 0.1), np.zeros(2), 1.0), limits,
                     method)            # a first check (compiles the kernel) before listening
        warm_up(self._executor.config)  # and the fast path's, and the follow-through's
        SwingSegment(0.0, 0.1, 0.1, np.tile(angle[:, None], 5) * [1, 0, 0, 0, 0]).motion()
        self.stats = LinkStats()
        self.lock = threading.Lock()
        self._stop = threading.Event()
        self._sock = socket.create_server((host, int(port)))
        self._sock.settimeout(POLL)
        self.address = self._sock.getsockname()[:2]
        self._epoch = time.monotonic()
        self._tick_time = 0.0          # arm time of the last tick commanded
        self._last_message: float | None = None   # arm time of the last authentic message
        self._last_sequence = -1
        self._running_sequence = 0     # the segment the arm runs (0: none yet)
        self._reference = (np.array(angle, dtype=float), np.zeros(2))   # the start hold
        self._threads = [threading.Thread(target=self._network, name="arm-link", daemon=True)]
        if self._simclock is None:
            self._threads.append(threading.Thread(target=self._control, name="arm-control",
                                                  daemon=True))

    # ------------------------------------------------------------------ life
    def start(self) -> ArmServer:
        self._epoch = time.monotonic()
        for t in self._threads:
            t.start()
        LOGGER.info("arm server listening on %s:%d", *self.address)
        return self

    def close(self) -> None:
        self._stop.set()
        for t in self._threads:
            if t.is_alive():
                t.join(timeout=2.0)
        self._sock.close()
        self.backend.close()

    def __enter__(self) -> ArmServer:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def executor(self) -> Executor:
        """The running plan (on the simulated clock, the one since the last reset)."""
        return self._executor if self._simclock is None else self._simclock.executor

    @property
    def simulated(self) -> SimulatedClock | None:
        """The simulated clock's state (None on the wall clock)."""
        return self._simclock

    def arm_time(self) -> float:
        """Seconds since the server started (the clock of t_a and t*); on the simulated
        clock, the time of the next tick."""
        if self._simclock is not None:
            return self._simclock.next_tick
        return time.monotonic() - self._epoch

    def wait(self, seconds: float) -> None:
        """Run for `seconds` (or until closed)."""
        self._stop.wait(seconds)

    def trace_rows(self) -> np.ndarray:
        """(n, 1 + len(Step)) the traced messages' sequences and steps [ns] (empty if off)."""
        if self._trace is None:
            return np.zeros((0, 1 + len(Step)), dtype=np.int64)
        with self.lock:
            return self._trace.rows()

    def _enter_realtime(self, thread: int) -> None:
        """The calling thread on its CPU (`pin`[thread]) and under SCHED_FIFO at `realtime`
        (if asked and permitted)."""
        if self.pin is not None:
            os.sched_setaffinity(0, {self.pin[thread]})     # 0: the calling thread
        if not self.realtime:
            return
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(self.realtime))
            with self.lock:
                self.stats.realtime_threads += 1
        except (OSError, AttributeError) as err:
            LOGGER.warning("realtime priority %d refused (%s): ordinary scheduling",
                           self.realtime, err)

    # ------------------------------------------------------------------ control thread
    def _control(self) -> None:
        self._enter_realtime(1)
        k = 0
        while not self._stop.is_set():
            t = k * self.period
            delay = self._epoch + t - time.monotonic()
            if delay > 0.0:
                time.sleep(delay)
            elif -delay > self.period:
                self.stats.late_ticks += 1
            with self.lock:
                ex = self.executor
                stalled = (self._last_message is not None
                           and t - self._last_message > self.watchdog)
                if stalled and ex.moving(t):
                    self._watchdog_stop(t, "stream stalled")
                self._last_message = None if stalled else self._last_message
                angle, velocity, acceleration = ex.reference(t)
                ex.prune(t)
                self._tick_time = t
                self._reference = (angle, velocity)
                self.stats.ticks += 1
            self.backend.command(t, angle, velocity, acceleration)
            k += 1

    def _watchdog_stop(self, t: float, why: str) -> None:
        """The executor's stop from arm time t (the caller holds the lock), counted and
        logged. Should the stop itself raise, the fault is counted and the fallback runs: the
        motion running at t goes on to its own checked end at rest, nothing later starts
        (`Executor.keep_running`), so neither the control nor the network thread dies."""
        try:
            outcome = self.executor.stop(t)
        except Exception:              # a fault in the stop must not end the thread calling it
            self.stats.faults += 1
            LOGGER.exception("the watchdog's stop at t = %.3f s raised", t)
            outcome = self.executor.keep_running(t, "the stop raised (fault counted)")
        self.stats.watchdog_stops += 1
        LOGGER.warning("watchdog at t = %.3f s (%s): rest in %.3f s%s", t, why,
                       outcome.duration, f" (the running motion kept: {outcome.reason})"
                       if outcome.kept else "")

    # ------------------------------------------------------------------ network thread
    def _network(self) -> None:
        self._enter_realtime(0)
        while not self._stop.is_set():
            try:
                conn, peer = self._sock.accept()
            except (TimeoutError, OSError):
                continue
            with self.lock:
                self.stats.connections += 1
            LOGGER.info("client %s:%d connected", *peer[:2])
            try:
                self._serve(conn)
            except Exception:          # a fault in one connection must not stop the server
                with self.lock:
                    self.stats.faults += 1
                LOGGER.exception("fault while serving %s:%d: connection closed", *peer[:2])
            finally:
                conn.close()
                with self.lock:
                    self.stats.disconnects += 1
                    t = self._tick_time + self.period      # the next tick on the wall clock
                    if self._simclock is None and self._executor.moving(t):
                        self._watchdog_stop(t, "disconnected")
                    self._last_message = None
                    clock = self._simclock
                    outcome = None if clock is None else clock.stop()
                    if clock is not None and outcome is not None:
                        self.stats.watchdog_stops += 1
                        LOGGER.warning("watchdog at simulated t = %.3f s (disconnected): rest "
                                       "in %.3f s", clock.next_tick, outcome.duration)
                LOGGER.info("client %s:%d disconnected", *peer[:2])

    def _serve(self, conn: socket.socket) -> None:
        """Serve one connection until it closes, breaks its framing or the server stops.

        Bytes go into one preallocated buffer (`recv_into`); each whole message is handled
        in place (a memoryview, and a uint8 array over the same bytes for the compiled
        check), so a message costs no copy. With `busy_poll` > 0 the loop retries the
        non-blocking socket for that long after each message before waiting in select.
        """
        conn.setblocking(False)
        conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        buffer = bytearray(RECEIVE_BYTES)
        view, array = memoryview(buffer), np.frombuffer(buffer, dtype=np.uint8)
        filled = 0
        begun = None
        spin_until = 0
        trace = self._trace
        with selectors.DefaultSelector() as sel:
            sel.register(conn, selectors.EVENT_READ)
            sel.register(self._sock, selectors.EVENT_READ)
            while not self._stop.is_set():
                if begun is not None and time.monotonic() - begun > PARTIAL_TIMEOUT:
                    self._refuse(conn, Verdict.TRUNCATED, "message incomplete after "
                                 f"{PARTIAL_TIMEOUT:g} s", -1)
                    return
                spinning = time.monotonic_ns() < spin_until
                if not spinning:
                    ready = {key.fileobj for key, _ in sel.select(POLL)}
                    if conn not in ready:
                        if self._sock in ready:    # the holder first: its EOF frees the link
                            self._turn_away()
                        continue
                    if trace is not None:
                        trace.mark(Step.WOKE)
                try:
                    n = conn.recv_into(view[filled:])
                except (BlockingIOError, InterruptedError):
                    if spinning:
                        time.sleep(0.0)            # the GIL to the control thread meanwhile
                    continue
                except OSError:
                    n = 0
                if spinning and trace is not None:
                    trace.mark(Step.WOKE)          # busy-polling: woken = the bytes in hand
                if n == 0:
                    if filled:
                        self._refuse(None, Verdict.TRUNCATED, f"{filled} bytes left "
                                     "when the connection closed", -1)
                    return
                received = time.monotonic_ns()
                if trace is not None:
                    trace.mark(Step.RECEIVED)
                filled += n
                start = 0
                while filled - start >= HEADER.size:
                    length = frame_length(view[start:start + HEADER.size])
                    if isinstance(length, Verdict):
                        self._refuse(conn, length, "header "
                                     f"{bytes(view[start:start + HEADER.size]).hex()}", -1)
                        return                      # framing lost: drop the connection
                    if filled - start < length:
                        break
                    self._handle(conn, view[start:start + length], array, start, received)
                    start += length
                if start:                           # an incomplete message to the front
                    view[:filled - start] = view[start:filled]
                    filled -= start
                begun = (begun or time.monotonic()) if filled else None
                if self.busy_poll:
                    spin_until = time.monotonic_ns() + int(self.busy_poll * 1e9)

    def _turn_away(self) -> None:
        """A second client while one holds the link: a BUSY status, then closed."""
        try:
            other, peer = self._sock.accept()
        except OSError:
            return
        with other:
            self._refuse(other, Verdict.BUSY, f"{peer[0]}:{peer[1]} while a client holds the "
                         "link", -1)

    def _handle(self, conn: socket.socket, message: memoryview, array: np.ndarray,
                offset: int, received: int) -> None:
        """One whole message (`message` = array[offset:offset + its length], in the receive
        buffer; valid during this call only)."""
        trace = self._trace
        if trace is not None:
            trace.mark(Step.FRAMED)
        refused = authenticate(self.key, message)
        if refused is not None:
            self._refuse(conn, refused, "", -1, received)
            return
        if trace is not None:
            trace.mark(Step.VERIFIED)
        fast = (message[3] == Kind.SEGMENT and self._simclock is None and LITTLE_ENDIAN
                and self.method == "compiled")
        decoded = None if fast else parse(message)
        if isinstance(decoded, Verdict):
            self._refuse(conn, decoded, "", -1, received)
            return
        sequence = HEADER.unpack_from(message)[4]
        if decoded is not None and decoded.kind in (Kind.STATUS, Kind.SIM_STATE):
            self._refuse(conn, Verdict.BAD_FRAME, "a status sent to the arm", sequence,
                         received)
            return
        with self.lock:
            if sequence <= self._last_sequence:
                replay = True
            else:
                replay = False
                self._last_sequence = sequence
                self._last_message = self._tick_time
        if replay:
            self._refuse(conn, Verdict.REPLAY, f"sequence {sequence} <= "
                         f"{self._last_sequence}", sequence, received)
            return
        if trace is not None:
            trace.mark(Step.SEQUENCED)
        if fast:
            self._install_message(conn, array, offset, sequence, received)
        else:
            assert decoded is not None
            self._execute(conn, decoded, received)

    def _install_message(self, conn: socket.socket, array: np.ndarray, offset: int,
                         sequence: int, received: int) -> None:
        """The fast path of a segment on the wall clock: parsed, checked and installed by
        `Executor.submit_message` under the lock; the acknowledgement before the
        bookkeeping."""
        trace = self._trace
        with self.lock:
            result = self._executor.submit_message(array, offset,
                                                   self._tick_time + self.period)
            if trace is not None:
                trace.mark(Step.CHECKED)
            if result.ok:
                self._running_sequence = sequence
        if not result.ok:
            self._refuse(conn, result.verdict, result.detail, sequence, received)
            return
        decided = time.monotonic()
        if trace is not None:
            trace.mark(Step.INSTALLED)
        self._reply(conn, Verdict.ACCEPTED, float("nan"), received, decided)
        if trace is not None:
            trace.mark(Step.ACKED)
            trace.keep(sequence)
        with self.lock:
            self.stats.accepted_segments += 1
            self.stats.accepted_sequences.append(sequence)
            self.stats.installs.append((sequence, received, int(decided * 1e9)))

    def _execute(self, conn: socket.socket, decoded: Decoded, received: int) -> None:
        content = decoded.content
        clock = float("nan")
        if isinstance(content, SimRequest):
            self._simulate(conn, decoded.sequence, content, received)
            return
        if isinstance(content, Heartbeat):
            with self.lock:
                self.stats.heartbeats += 1
            clock = content.clock
        else:
            assert isinstance(content, SwingSegment)
            with self.lock:
                if self._simclock is not None:
                    result = self._simclock.submit(content)
                else:
                    result = self.executor.submit(content, self._tick_time + self.period)
                if result.ok:
                    self._running_sequence = decoded.sequence
                    self.stats.accepted_segments += 1
                    self.stats.accepted_sequences.append(decoded.sequence)
                    self.stats.installs.append((decoded.sequence, received,
                                                time.monotonic_ns()))
            if not result.ok:
                self._refuse(conn, result.verdict, result.detail, decoded.sequence, received)
                return
        self._reply(conn, Verdict.ACCEPTED, clock, received)

    def _simulate(self, conn: socket.socket, sequence: int, request: SimRequest,
                  received: int) -> None:
        """A simulation request: refused on the wall clock, else carried out and answered
        with the simulated arm's state (a refused request is counted and logged too)."""
        if self._simclock is None:
            self._refuse(conn, Verdict.NOT_SIMULATED, f"{request.op.name} to an arm on the "
                         "wall clock", sequence, received)
            return
        with self.lock:
            state = self._simclock.answer(request, self._running_sequence)
            if state.verdict is Verdict.ACCEPTED and request.op is SimOp.TICK:
                self.stats.ticks += 1
                self._tick_time = state.t
                self._reference = (state.ref_angle, state.ref_velocity)
            last = max(self._last_sequence, 0)
        if state.verdict is not Verdict.ACCEPTED:
            self._count_refusal(state.verdict, f"{request.op.name} {request.arguments[:3]}",
                                sequence)
        try:
            conn.send(encode(self.key, last, state))
        except (BlockingIOError, InterruptedError, OSError):
            with self.lock:
                self.stats.dropped_replies += 1

    def _count_refusal(self, verdict: Verdict, detail: str, sequence: int) -> None:
        with self.lock:
            self.stats.refused[verdict] += 1
            n = self.stats.refused[verdict]
        if n <= 10 or np.log10(n).is_integer():
            LOGGER.warning("refused (%s, #%d) sequence %d: %s", verdict.name, n, sequence, detail)

    def _refuse(self, conn: socket.socket | None, verdict: Verdict, detail: str,
                sequence: int, received: int | None = None) -> None:
        self._count_refusal(verdict, detail, sequence)
        if conn is not None:
            self._reply(conn, verdict, float("nan"), received)

    def _reply(self, conn: socket.socket, verdict: Verdict, clock: float,
               received: int | None = None, decided: float | None = None) -> None:
        decided = time.monotonic() if decided is None else decided
        with self.lock:
            angle, velocity = self._reference
            status = Status(verdict, self.stats.refused_total, self._running_sequence,
                            self.arm_time(), clock, angle, velocity,
                            received * 1e-9 if received is not None else float("nan"), decided)
            last = max(self._last_sequence, 0)
        try:
            conn.send(encode(self.key, last, status))
        except (BlockingIOError, InterruptedError, OSError):
            with self.lock:
                self.stats.dropped_replies += 1
