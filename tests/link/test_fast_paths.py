"""The arm side's faster per-segment code gives the numbers of its reference forms: `Motion.at`
(Python floats) equals `Motion.state` (NumPy) bit for bit, the compiled tick times equal
`safety._tick_times`, the follow-through is the law's stop, and a T_f far too short is
refused (not at rest), not an error in the server's thread."""

from __future__ import annotations

import numpy as np
import pytest

from tests.link.helpers import START, swing
from wambat.link.protocol import Verdict
from wambat.link.safety import SafetyLimits, _tick_times, check_segment
from wambat.link.safety_kernel import tick_times
from wambat.link.segment import SwingSegment, arm_stop_limits
from wambat.trajectory.follow_through import follow_through

REST = (START, np.zeros(2), np.zeros(2))


def test_motion_at_equals_state_bit_for_bit():
    rng = np.random.default_rng(42)
    motion = swing(REST, 0.1).motion()
    for t in rng.uniform(-0.2, 1.2, 3000):
        at = motion.at(t)
        state = motion.state(np.array([t]))
        assert all(np.array_equal(a, s[:, 0]) for a, s in zip(at, state, strict=True)), t


def test_follow_through_is_the_law_of_trajectory_follow_through():
    segment = swing(REST, 0.1)
    motion = segment.motion()
    a, v, acc, _ = motion.state(np.array([segment.t_star]))
    expected = follow_through(a[:, 0], v[:, 0], acc[:, 0], arm_stop_limits())
    assert np.allclose(motion.breaks[1:] - segment.tau, expected.breaks, rtol=0, atol=1e-15)
    assert np.allclose(motion.coefficients[1:], expected.coefficients, rtol=1e-13, atol=1e-13)
    assert motion.duration == pytest.approx(segment.tau + segment.follow_through, abs=1e-15)


def test_compiled_tick_times_equal_the_reference():
    rng = np.random.default_rng(7)
    for t0, duration in zip(rng.uniform(0.0, 100.0, 300), rng.uniform(0.0, 2.0, 300),
                            strict=True):
        segment = SwingSegment(t0, t0 + 0.5 * duration + 1e-3, 0.5 * duration + 1e-3,
                               np.zeros((2, 5)))
        motion = segment.motion()
        expected = _tick_times(motion, 0.002) - motion.t0
        assert np.array_equal(tick_times(motion.t0, motion.end, 0.002), expected)


def test_underflowing_follow_through_is_refused(arm):
    limits = SafetyLimits.from_arm(arm)
    good = swing(REST, 0.1)
    tiny = SwingSegment(good.t_a, good.t_star, 1e-120, good.coefficients)
    result = check_segment(arm, tiny, REST, 0.1, limits)
    assert result.verdict is Verdict.NOT_AT_REST         # the stop cut at T_f: not at rest


def test_tag_is_hmac_sha256_of_the_message():
    """The keyed-once tag equals the standard library's one-shot HMAC-SHA256, for two keys
    used in turn (each its own cached state)."""
    import hashlib
    import hmac

    from wambat.link.protocol import _tag

    rng = np.random.default_rng(3)
    keys = [bytes(rng.integers(0, 256, 32, dtype=np.uint8)) for _ in range(2)]
    for i in range(200):
        key, data = keys[i % 2], bytes(rng.integers(0, 256, int(rng.integers(0, 300)),
                                                    dtype=np.uint8))
        assert _tag(key, data) == hmac.new(key, data, hashlib.sha256).digest()
