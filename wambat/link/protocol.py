"""The link's wire protocol, version 1: framed, sequenced, HMAC-SHA256-authenticated messages.

The paper sent each new plan to the WAM's controller in a 147-byte TCP packet in about
0.25 ms (Jia, Gardner, Mu, IJRR 2019, Appendix G). A segment message here is 146 bytes,
tag included. Every message, little-endian (`struct` "<"):

    offset size  field
    0      2     magic b"WB"
    2      1     version (1)
    3      1     kind: 1 segment, 2 heartbeat (client → arm), 3 status (arm → client),
                 4 simulation request (client → arm), 5 simulated state (arm → client)
    4      2     length: bytes of the whole message, tag included (u16)
    6      4     sequence (u32): strictly increasing over the client's messages
    10     n     body (by kind, below)
    10+n   32    HMAC-SHA256 over bytes [0, 10+n) with the shared key

    segment (n = 104): t_a, t*, T_f (3 × f64, arm time [s]); c0..c4 of J1, then of J2
        (10 × f64, eq. (59)) — 146 bytes
    heartbeat (n = 8): client's clock (f64 [s], echoed in the status) — 50 bytes
    status (n = 76): verdict (u8), 3 reserved zero bytes, refused count (u32), sequence of
        the segment the arm runs (u32; 0 before any), arm time (f64), echoed client clock
        (f64), reference angle J1, J2 and velocity J1, J2 (4 × f64), when the arm had the
        whole message and when it decided (2 × f64, the host's monotonic clock [s], NaN if
        unknown) — 118 bytes; its sequence field is the last authentic sequence the arm saw
        (a client continues numbering from it)
    simulation request (n = 88; only a server on the simulated clock, `wambat.link.simclock`):
        op (u8: 1 reset, 2 tick, 3 probe, 4 jump), 7 reserved zero bytes, 10 × f64 arguments
        (`SimOp`) — 130 bytes
    simulated state (n = 152): verdict (u8), saturation bits (u8: bit j = joint j), 2 zero
        bytes, sequence of the segment the arm runs (u32), then 18 × f64: arm time, angle,
        velocity, torque, tracking error, reference angle, velocity, acceleration (2 each),
        mass matrix M11, M12, M22 (NaN unless probed) — 194 bytes

`decode` never raises on bytes from the wire: it returns a `Decoded` message or a `Verdict`
saying why the bytes were refused; tags are compared with `hmac.compare_digest`.
"""

from __future__ import annotations

import enum
import functools
import hmac
import struct
from dataclasses import dataclass

import numpy as np

from wambat.errors import InputError
from wambat.link.segment import SwingSegment

__all__ = [
    "HEADER",
    "MAGIC",
    "MAX_MESSAGE",
    "MIN_KEY_BYTES",
    "SIZES",
    "TAG_BYTES",
    "VERSION",
    "Decoded",
    "Heartbeat",
    "Kind",
    "Status",
    "SimOp",
    "SimRequest",
    "SimState",
    "Verdict",
    "authenticate",
    "decode",
    "encode",
    "parse",
    "check_key",
    "frame_length",
]

MAGIC = b"WB"
VERSION = 1
HEADER = struct.Struct("<2sBBHI")          # magic, version, kind, length, sequence: 10 bytes
TAG_BYTES = 32                             # HMAC-SHA256
MIN_KEY_BYTES = 16                         # shorter shared keys are refused
SEQUENCE_MAX = 2**32 - 1


class Kind(enum.IntEnum):
    SEGMENT = 1
    HEARTBEAT = 2
    STATUS = 3
    SIM = 4            # a simulation request (simulated clock only)
    SIM_STATE = 5      # the simulated arm's answer to one


class Verdict(enum.IntEnum):
    """What the arm did with a message (0 = accepted); sent back in each status."""

    ACCEPTED = 0
    BAD_FRAME = 1       # magic, version, kind or length field wrong
    TRUNCATED = 2       # the connection ended or stalled inside a message
    OVERSIZED = 3       # length field larger than any message
    BAD_TAG = 4         # HMAC does not match (wrong key or altered bytes)
    REPLAY = 5          # sequence not above the last accepted one
    NOT_FINITE = 6      # a NaN or infinity in the segment
    BAD_TIMING = 7      # t* ≤ t_a, T_f ≤ 0, too long, t_a in the past or too far ahead
    DISCONTINUOUS = 8   # angle, velocity or acceleration at t_a differ from the reference
    ANGLE = 9           # leaves the angle range or the WAM's joint stops
    VELOCITY = 10
    ACCELERATION = 11
    JERK = 12
    TORQUE = 13
    NOT_AT_REST = 14    # the motion does not end at rest
    BUSY = 15           # another client holds the link
    NOT_SIMULATED = 16  # a simulation request to an arm on the wall clock
    BAD_REQUEST = 17    # a simulation request with an unknown op or arguments out of range


class SimOp(enum.IntEnum):
    """Simulation requests (the server's simulated clock; `wambat.link.simclock`).

    RESET: arguments angle J1, J2 [rad], mass scale, inertia scale, armature [kg m²] and
    viscous friction [N m s/rad] of J1, J2 (the episode's true arm), the clock back to 0;
    TICK: argument the tick's time t [s] (must be the arm's next tick): one control period;
    PROBE: argument t [s] inside the last tick: the arm's state there and its mass matrix;
    JUMP: arguments t [s] inside the last tick and Δω J1, J2 [rad/s] (a strike, eq. (56)):
    the last tick redone with the velocity jump at t.
    """

    RESET = 1
    TICK = 2
    PROBE = 3
    JUMP = 4


_BODIES = {Kind.SEGMENT: struct.Struct("<13d"), Kind.HEARTBEAT: struct.Struct("<d"),
           Kind.STATUS: struct.Struct("<B3xIIdd4d2d"), Kind.SIM: struct.Struct("<B7x10d"),
           Kind.SIM_STATE: struct.Struct("<BB2xI18d")}
SIM_ARGUMENTS = 10
_SEGMENT = struct.Struct("<2sBBHI13d")     # header and segment body, packed at once
SIZES = {kind: HEADER.size + body.size + TAG_BYTES for kind, body in _BODIES.items()}
MAX_MESSAGE = max(SIZES.values())


@dataclass(frozen=True)
class Heartbeat:
    """Keeps the watchdog fed; `clock` [s] is the sender's, echoed in the status."""

    clock: float


@dataclass(frozen=True)
class Status:
    """The arm's answer to each message."""

    verdict: Verdict
    refused: int              # messages refused since the server started
    segment: int              # sequence of the last segment accepted (0: none yet)
    arm_time: float           # [s] the arm's clock when it answered
    clock: float              # [s] the heartbeat's clock echoed (NaN for other messages)
    angle: np.ndarray         # (2,) reference angle now [rad]
    velocity: np.ndarray      # (2,) reference velocity now [rad/s]
    received: float = float("nan")   # [s] time.monotonic() when the arm had the message
    decided: float = float("nan")    # [s] time.monotonic() of the verdict (installation)


@dataclass(frozen=True)
class SimRequest:
    """A simulation request: `op` and its arguments (10,) (unused ones 0; see `SimOp`)."""

    op: SimOp
    arguments: tuple[float, ...] = (0.0,) * SIM_ARGUMENTS

    def __post_init__(self) -> None:
        values = tuple(float(v) for v in self.arguments)
        if len(values) > SIM_ARGUMENTS:
            raise InputError(f"simulation request has {len(values)} arguments, at most "
                             f"{SIM_ARGUMENTS}")
        object.__setattr__(self, "arguments", values + (0.0,) * (SIM_ARGUMENTS - len(values)))


@dataclass(frozen=True)
class SimState:
    """The simulated arm after a request: arm time t [s]; angle, velocity (2,) [rad, rad/s];
    torque (2,) the drives gave over the tick [N m]; saturated (2,) bool; tracking error (2,)
    φ_r − φ at the tick's start [rad]; the reference angle, velocity, acceleration (2,) of the
    tick; mass matrix (2, 2) [kg m²] (NaN unless probed); segment: sequence of the running
    segment (0: none)."""

    verdict: Verdict
    segment: int
    t: float
    angle: np.ndarray
    velocity: np.ndarray
    torque: np.ndarray
    saturated: np.ndarray
    tracking_error: np.ndarray
    ref_angle: np.ndarray
    ref_velocity: np.ndarray
    ref_acceleration: np.ndarray
    mass_matrix: np.ndarray


def _sim_state_values(s: SimState) -> tuple:
    bits = int(bool(s.saturated[0])) | (int(bool(s.saturated[1])) << 1)
    m = np.asarray(s.mass_matrix, float)
    vectors = (s.angle, s.velocity, s.torque, s.tracking_error, s.ref_angle, s.ref_velocity,
               s.ref_acceleration)
    return (int(s.verdict), bits, int(s.segment), s.t,
            *(float(x) for v in vectors for x in np.asarray(v, float).reshape(2)),
            m[0, 0], m[0, 1], m[1, 1])


def _sim_state(values: tuple) -> SimState | Verdict:
    try:
        verdict = Verdict(values[0])
    except ValueError:
        return Verdict.BAD_FRAME
    bits, f = values[1], values[4:]
    pairs = [np.array(f[i:i + 2]) for i in range(0, 14, 2)]
    m11, m12, m22 = f[14:17]
    angle, velocity, torque, error, ref_angle, ref_velocity, ref_acceleration = pairs
    return SimState(verdict, values[2], values[3], angle, velocity, torque,
                    np.array([bool(bits & 1), bool(bits & 2)]), error, ref_angle, ref_velocity,
                    ref_acceleration, np.array([[m11, m12], [m12, m22]]))


@dataclass(frozen=True)
class Decoded:
    """An authenticated message: its kind, sequence and content."""

    kind: Kind
    sequence: int
    content: SwingSegment | Heartbeat | Status | SimRequest | SimState


@functools.lru_cache(maxsize=8)
def _keyed(key: bytes) -> hmac.HMAC:
    """HMAC-SHA256 keyed once: each tag copies it (no key schedule, no digest look-up)."""
    return hmac.new(key, digestmod="sha256")


def _tag(key: bytes, data: bytes | memoryview) -> bytes:
    mac = _keyed(key).copy()
    mac.update(data)
    return mac.digest()


def check_key(key: bytes) -> bytes:
    """The key as bytes, at least MIN_KEY_BYTES long (else InputError, not naming its bytes)."""
    if not isinstance(key, bytes | bytearray) or len(key) < MIN_KEY_BYTES:
        size = len(key) if isinstance(key, bytes | bytearray) else type(key).__name__
        raise InputError(f"link key has {size} bytes, must be bytes of length >= {MIN_KEY_BYTES}")
    return bytes(key)


def encode(key: bytes, sequence: int,
           content: SwingSegment | Heartbeat | Status | SimRequest | SimState) -> bytes:
    """The framed, tagged message (bytes) for `content` with `sequence` (0 ≤ sequence < 2³²)."""
    if not 0 <= int(sequence) <= SEQUENCE_MAX:
        raise InputError(f"sequence = {sequence!r} must lie in [0, {SEQUENCE_MAX}]")
    if isinstance(content, SwingSegment):             # the hot path: one pack, Python floats
        head_body = _SEGMENT.pack(MAGIC, VERSION, Kind.SEGMENT, SIZES[Kind.SEGMENT],
                                  int(sequence), content.t_a, content.t_star,
                                  content.follow_through, *content.coefficients.ravel().tolist())
        return head_body + _tag(key, head_body)
    if isinstance(content, Heartbeat):
        kind = Kind.HEARTBEAT
        body = _BODIES[kind].pack(content.clock)
    elif isinstance(content, Status):
        kind = Kind.STATUS
        body = _BODIES[kind].pack(int(content.verdict), int(content.refused),
                                  int(content.segment), content.arm_time,
                                  content.clock, *np.asarray(content.angle, float).tolist(),
                                  *np.asarray(content.velocity, float).tolist(), content.received,
                                  content.decided)
    elif isinstance(content, SimRequest):
        kind = Kind.SIM
        body = _BODIES[kind].pack(int(content.op), *content.arguments)
    elif isinstance(content, SimState):
        kind = Kind.SIM_STATE
        body = _BODIES[kind].pack(*_sim_state_values(content))
    else:
        raise InputError(f"content of type {type(content).__name__} cannot be encoded")
    head = HEADER.pack(MAGIC, VERSION, int(kind), SIZES[kind], int(sequence))
    return head + body + _tag(key, head + body)


_KIND_OF = {int(k): k for k in Kind}       # wire byte → Kind


def frame_length(header: bytes | bytearray | memoryview) -> int | Verdict:
    """From the first HEADER.size bytes (of a longer buffer too): the whole message's length,
    or why it is refused."""
    magic, version, kind, length, _ = HEADER.unpack_from(header)
    if magic != MAGIC or version != VERSION:
        return Verdict.BAD_FRAME
    if length > MAX_MESSAGE:
        return Verdict.OVERSIZED
    known = _KIND_OF.get(kind)
    if known is None:
        return Verdict.BAD_FRAME
    return length if length == SIZES[known] else Verdict.BAD_FRAME


def authenticate(key: bytes, data: bytes | memoryview) -> Verdict | None:
    """Framing and HMAC of one whole message (bytes-like): None if it is authentic, else
    the `Verdict` that refuses it (the first half of `decode`)."""
    if len(data) < HEADER.size:
        return Verdict.TRUNCATED
    length = frame_length(data)
    if isinstance(length, Verdict):
        return length
    if len(data) < length:
        return Verdict.TRUNCATED
    if len(data) > length:
        return Verdict.OVERSIZED
    if not hmac.compare_digest(_tag(key, data[:-TAG_BYTES]), data[-TAG_BYTES:]):
        return Verdict.BAD_TAG
    return None


def parse(data: bytes | memoryview) -> Decoded | Verdict:
    """The content of an authenticated message (`authenticate` returned None): the second
    half of `decode`; a `Verdict` if its body does not make sense."""
    sequence = HEADER.unpack_from(data)[4]
    kind = _KIND_OF[data[3]]
    values = _BODIES[kind].unpack_from(data, HEADER.size)
    content: SwingSegment | Heartbeat | Status | SimRequest | SimState
    if kind is Kind.SEGMENT:
        content = SwingSegment(values[0], values[1], values[2], np.reshape(values[3:], (2, 5)))
    elif kind is Kind.HEARTBEAT:
        content = Heartbeat(values[0])
    elif kind is Kind.SIM:
        try:
            content = SimRequest(SimOp(values[0]), values[1:])
        except ValueError:
            return Verdict.BAD_REQUEST
    elif kind is Kind.SIM_STATE:
        state = _sim_state(values)
        if isinstance(state, Verdict):
            return state
        content = state
    else:
        try:
            verdict = Verdict(values[0])
        except ValueError:
            return Verdict.BAD_FRAME
        content = Status(verdict, values[1], values[2], values[3], values[4],
                         np.array(values[5:7]), np.array(values[7:9]), values[9], values[10])
    return Decoded(kind, sequence, content)


def decode(key: bytes, data: bytes | memoryview) -> Decoded | Verdict:
    """Parse and authenticate one whole message (bytes-like); a `Verdict` when refused."""
    refused = authenticate(key, data)
    return refused if refused is not None else parse(data)
