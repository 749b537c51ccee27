"""The wire protocol: sizes, round trips, and that no altered or foreign message decodes."""

from __future__ import annotations

import numpy as np

from tests.link.helpers import KEY, START, swing
from wambat.link.protocol import (
    MAX_MESSAGE,
    SIZES,
    Decoded,
    Heartbeat,
    Kind,
    Status,
    Verdict,
    decode,
    encode,
)
from wambat.link.segment import SwingSegment

PAPER_PACKET = 147   # bytes, Appendix G


def _segment() -> SwingSegment:
    return swing((START, np.zeros(2), np.zeros(2)), 1.0)


def test_segment_message_fits_the_papers_packet_with_its_tag():
    message = encode(KEY, 1, _segment())
    assert len(message) == SIZES[Kind.SEGMENT] == 146 <= PAPER_PACKET


def test_round_trip_keeps_every_value_bit_for_bit():
    seg = _segment()
    decoded = decode(KEY, encode(KEY, 42, seg))
    assert isinstance(decoded, Decoded) and decoded.sequence == 42
    got = decoded.content
    assert (got.t_a, got.t_star, got.follow_through) == (seg.t_a, seg.t_star, seg.follow_through)
    assert np.array_equal(got.coefficients, seg.coefficients)
    status = Status(Verdict.TORQUE, 3, 41, 1.5, 0.25, np.array([1.0, 2.0]),
                    np.array([3.0, 4.0]), 10.5, 10.75)
    back = decode(KEY, encode(KEY, 7, status)).content
    assert back.verdict is Verdict.TORQUE and back.refused == 3 and back.clock == 0.25
    assert back.segment == 41 and (back.received, back.decided) == (10.5, 10.75)
    assert np.array_equal(back.velocity, [3.0, 4.0])
    assert decode(KEY, encode(KEY, 8, Heartbeat(9.5))).content == Heartbeat(9.5)


def test_wrong_key_truncation_and_oversize_are_refused_with_their_reason():
    message = encode(KEY, 1, _segment())
    assert decode(b"another-key-0123456789", message) is Verdict.BAD_TAG
    assert decode(KEY, message[:-1]) is Verdict.TRUNCATED
    assert decode(KEY, message[:5]) is Verdict.TRUNCATED
    assert decode(KEY, message + b"\0") is Verdict.OVERSIZED
    big = bytearray(message)
    big[4:6] = (MAX_MESSAGE + 1).to_bytes(2, "little")
    assert decode(KEY, bytes(big)) is Verdict.OVERSIZED
    wrong_version = bytearray(message)
    wrong_version[2] = 2
    assert decode(KEY, bytes(wrong_version)) is Verdict.BAD_FRAME


def test_ten_thousand_mutated_messages_none_decodes():
    """Random bit flips, byte changes, cuts, extensions and garbage (seeded): every one is
    refused, and the refusals are of the framing, size or tag kinds."""
    rng = np.random.default_rng(42)
    originals = [encode(KEY, 5, _segment()), encode(KEY, 6, Heartbeat(1.0))]
    reasons = set()
    for i in range(10_000):
        data = bytearray(originals[i % 2])
        kind = i % 5
        if kind == 0:                                   # flip 1-3 distinct bits
            for p in rng.choice(len(data) * 8, int(rng.integers(1, 4)), replace=False):
                data[p // 8] ^= 1 << (p % 8)
        elif kind == 1:                                 # replace a byte
            p = rng.integers(0, len(data))
            data[p] = (data[p] + rng.integers(1, 256)) % 256
        elif kind == 2:                                 # cut
            data = data[: rng.integers(0, len(data))]
        elif kind == 3:                                 # extend
            data += rng.bytes(int(rng.integers(1, 40)))
        else:                                           # garbage of a plausible size
            data = bytearray(rng.bytes(int(rng.integers(0, 200))))
        result = decode(KEY, bytes(data))
        assert isinstance(result, Verdict), f"mutation {i} decoded"
        reasons.add(result)
    assert reasons <= {Verdict.BAD_FRAME, Verdict.TRUNCATED, Verdict.OVERSIZED, Verdict.BAD_TAG}
    assert Verdict.BAD_TAG in reasons and Verdict.TRUNCATED in reasons


def test_a_planned_quartic_swing_becomes_a_segment(arm):
    """The planner's ArmTrajectory of quartics maps onto the segment bit for bit; a
    trajectory without coefficients is refused with the generator's name."""
    import pytest

    from wambat.errors import InputError
    from wambat.link.client import segment_from_plan
    from wambat.planning.types import ArmTrajectory
    from wambat.trajectory.base import StartState, Terminal
    from wambat.trajectory.quartic.generator import plan

    limits = arm.limits
    joints = tuple(plan(StartState(START[k]), Terminal(START[k] + 0.1, 0.5), 0.3, limits[k])
                   for k in range(2))
    trajectory = ArmTrajectory(2.0, 2.3, joints, "quartic")
    seg = segment_from_plan(trajectory, 0.4)
    assert (seg.t_a, seg.t_star, seg.follow_through) == (2.0, 2.3, 0.4)
    for k in range(2):
        assert np.array_equal(seg.coefficients[k], joints[k].coefficients)
        s = np.linspace(0.0, 0.3, 7)
        assert np.allclose(seg.motion().state(2.0 + s)[0][k], joints[k].sample(s)[0],
                           atol=1e-12)
    with pytest.raises(InputError, match="'ruckig'"):
        segment_from_plan(ArmTrajectory(2.0, 2.3, (object(), object()), "ruckig"), 0.4)


def test_segment_encoding_is_the_documented_layout():
    """The segment's one-pack encoding equals header + body + HMAC-SHA256 laid out field by
    field as docs/arm-link.md gives them (200 random segments)."""
    import hashlib
    import hmac
    import struct

    rng = np.random.default_rng(11)
    for _ in range(200):
        c = rng.normal(0.0, 10.0, (2, 5))
        segment = SwingSegment(*rng.uniform(0.0, 100.0, 3), c)
        sequence = int(rng.integers(0, 2**32))
        signed = (b"WB" + bytes([1, 1]) + struct.pack("<H", 146) + struct.pack("<I", sequence)
                  + struct.pack("<3d", segment.t_a, segment.t_star, segment.follow_through)
                  + b"".join(struct.pack("<d", v) for v in c.reshape(-1)))
        expected = signed + hmac.new(KEY, signed, hashlib.sha256).digest()
        assert encode(KEY, sequence, segment) == expected
