"""The link's wire protocol, version 1: framed, sequenced, HMAC-SHA256-authenticated messages.

The paper sent each new plan to the WAM's controller in a 147-byte TCP packet in about
0.25 ms (Jia, Gardner, Mu, IJRR 2019, Appendix G). A segment message here is 146 bytes,
tag included. Every message, little-endian (`struct` "<"):

    offset size  field
    0      2     magic b"WB"
    2      1     version (1)
    3      1     kind: 1 segment, 2 heartbeat (client → arm), 3 status (arm → client)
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

`decode` never raises on bytes from the wire: it returns a `Decoded` message or a `Verdict`
saying why the bytes were refused; tags are compared with `hmac.compare_digest`.
"""

from __future__ import annotations

import enum
import hashlib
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
    "Verdict",
    "decode",
    "encode",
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


_BODIES = {Kind.SEGMENT: struct.Struct("<13d"), Kind.HEARTBEAT: struct.Struct("<d"),
           Kind.STATUS: struct.Struct("<B3xIIdd4d2d")}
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
class Decoded:
    """An authenticated message: its kind, sequence and content."""

    kind: Kind
    sequence: int
    content: SwingSegment | Heartbeat | Status


def _tag(key: bytes, data: bytes) -> bytes:
    return hmac.new(key, data, hashlib.sha256).digest()


def check_key(key: bytes) -> bytes:
    """The key as bytes, at least MIN_KEY_BYTES long (else InputError, not naming its bytes)."""
    if not isinstance(key, bytes | bytearray) or len(key) < MIN_KEY_BYTES:
        size = len(key) if isinstance(key, bytes | bytearray) else type(key).__name__
        raise InputError(f"link key has {size} bytes, must be bytes of length >= {MIN_KEY_BYTES}")
    return bytes(key)


def encode(key: bytes, sequence: int, content: SwingSegment | Heartbeat | Status) -> bytes:
    """The framed, tagged message (bytes) for `content` with `sequence` (0 ≤ sequence < 2³²)."""
    if not 0 <= int(sequence) <= SEQUENCE_MAX:
        raise InputError(f"sequence = {sequence!r} must lie in [0, {SEQUENCE_MAX}]")
    if isinstance(content, SwingSegment):
        kind = Kind.SEGMENT
        body = _BODIES[kind].pack(content.t_a, content.t_star, content.follow_through,
                                  *content.coefficients.reshape(-1))
    elif isinstance(content, Heartbeat):
        kind = Kind.HEARTBEAT
        body = _BODIES[kind].pack(content.clock)
    elif isinstance(content, Status):
        kind = Kind.STATUS
        body = _BODIES[kind].pack(int(content.verdict), int(content.refused),
                                  int(content.segment), content.arm_time,
                                  content.clock, *np.asarray(content.angle, float),
                                  *np.asarray(content.velocity, float), content.received,
                                  content.decided)
    else:
        raise InputError(f"content of type {type(content).__name__} cannot be encoded")
    head = HEADER.pack(MAGIC, VERSION, int(kind), SIZES[kind], int(sequence))
    return head + body + _tag(key, head + body)


def frame_length(header: bytes) -> int | Verdict:
    """From the first HEADER.size bytes: the whole message's length, or why it is refused."""
    magic, version, kind, length, _ = HEADER.unpack(header)
    if magic != MAGIC or version != VERSION:
        return Verdict.BAD_FRAME
    if length > MAX_MESSAGE:
        return Verdict.OVERSIZED
    try:
        expected = SIZES[Kind(kind)]
    except ValueError:
        return Verdict.BAD_FRAME
    return length if length == expected else Verdict.BAD_FRAME


def decode(key: bytes, data: bytes) -> Decoded | Verdict:
    """Parse and authenticate one whole message (bytes); a `Verdict` when refused."""
    if len(data) < HEADER.size:
        return Verdict.TRUNCATED
    length = frame_length(data[:HEADER.size])
    if isinstance(length, Verdict):
        return length
    if len(data) < length:
        return Verdict.TRUNCATED
    if len(data) > length:
        return Verdict.OVERSIZED
    signed, tag = data[:-TAG_BYTES], data[-TAG_BYTES:]
    if not hmac.compare_digest(_tag(key, signed), tag):
        return Verdict.BAD_TAG
    _, _, kind, _, sequence = HEADER.unpack(data[:HEADER.size])
    kind = Kind(kind)
    values = _BODIES[kind].unpack(signed[HEADER.size:])
    content: SwingSegment | Heartbeat | Status
    if kind is Kind.SEGMENT:
        content = SwingSegment(values[0], values[1], values[2], np.reshape(values[3:], (2, 5)))
    elif kind is Kind.HEARTBEAT:
        content = Heartbeat(values[0])
    else:
        try:
            verdict = Verdict(values[0])
        except ValueError:
            return Verdict.BAD_FRAME
        content = Status(verdict, values[1], values[2], values[3], values[4],
                         np.array(values[5:7]), np.array(values[7:9]), values[9], values[10])
    return Decoded(kind, sequence, content)
