"""The server's compiled fast path (`Executor.submit_message`, `wambat.link.segment_check`)
gives the reference checks' verdicts (`Executor.submit`: `check_segment`, `check_motion`) on
accepted streams and on every kind of refusal, installs the same motion, and its compiled
reference-at-t equals `Motion.at` bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from tests.link.helpers import KEY, START, swing
from wambat.bench.link import AWAY, HOME, SwingStream
from wambat.link.executor import Executor
from wambat.link.protocol import Verdict, encode
from wambat.link.safety import SafetyLimits, _kernel_parameters, check_motion
from wambat.link.segment import SwingSegment, hold, rest_motion
from wambat.link.segment_check import (
    MOTION_BREAKS,
    MOTION_PIECES,
    OUT,
    _reference_at,
    check_motion_arrays,
    limits_config,
    segment_motion_arrays,
    stop_magnitudes,
)

PERIOD = 0.002


def _arrays(motion):
    return (motion.t0, motion.breaks, np.ascontiguousarray(motion.coefficients),
            motion.hold_angle)


def _message(segment: SwingSegment, sequence: int = 1) -> np.ndarray:
    """The segment's wire message inside a larger buffer at offset 7 (as in the server's)."""
    buffer = bytearray(7) + encode(KEY, sequence, segment) + bytearray(5)
    return np.frombuffer(buffer, dtype=np.uint8)


def _pair(arm, angle=START):
    limits = SafetyLimits.from_arm(arm)
    return Executor(arm, limits, np.asarray(angle)), Executor(arm, limits, np.asarray(angle))


def _same_plan(a: Executor, b: Executor, times) -> bool:
    return all(np.array_equal(x, y) for t in times
               for x, y in zip(a.reference(t), b.reference(t), strict=True))


def test_a_stream_gives_the_reference_verdicts_and_plan(arm):
    """200 re-planned swings (every 10 ms, as the bench's planner stand-in sends them): the
    fast path accepts exactly what the reference accepts and runs the same references."""
    fast, ref = _pair(arm, HOME)
    planner = SwingStream(arm, HOME, AWAY, motion=hold(0.0, np.asarray(HOME)))
    verdicts = []
    for k in range(200):
        t = 0.01 * k
        segment = planner.next(t)
        got = fast.submit_message(_message(segment, k + 1), 7, t + PERIOD)
        want = ref.submit(segment, t + PERIOD)
        assert got.verdict is want.verdict and got.detail == want.detail, k
        verdicts.append(got.verdict)
        if got.ok:
            planner.accepted(segment)
        fast.prune(t)
        ref.prune(t)
    assert verdicts.count(Verdict.ACCEPTED) >= 190
    assert _same_plan(fast, ref, np.linspace(0.0, 3.0, 1501))
    assert fast.disagreements == 0


def _refusals(executor: Executor):
    """(segment, now, expected verdict): one of each refusal the checks make."""
    ref = executor.reference(0.1)
    good = swing(ref, 0.1)
    c = good.coefficients.copy()
    nan = c.copy()
    nan[1, 3] = np.nan
    jump = c.copy()
    jump[0, 0] += 1e-3
    yield good, 0.05, Verdict.ACCEPTED
    yield SwingSegment(0.1, 0.4, 0.4, nan), 0.05, Verdict.NOT_FINITE
    yield SwingSegment(0.1, 0.4, np.inf, c), 0.05, Verdict.NOT_FINITE
    yield SwingSegment(0.1, 0.1, 0.4, c), 0.05, Verdict.BAD_TIMING
    yield SwingSegment(0.1, 0.4, -0.1, c), 0.05, Verdict.BAD_TIMING
    yield SwingSegment(0.1, 0.4, 5.0, c), 0.05, Verdict.BAD_TIMING
    yield good, 0.2, Verdict.BAD_TIMING                       # t_a already past
    yield good, 0.1 - 1.5, Verdict.BAD_TIMING                 # t_a too far ahead
    yield SwingSegment(0.1, 0.4, 0.4, jump), 0.05, Verdict.DISCONTINUOUS
    yield swing(ref, 0.1, speed=(3.0, 2.5)), 0.05, None       # a limit (the law's verdict)
    yield swing(ref, 0.1, target=(0.6, 3.0), speed=(0.0, 0.0)), 0.05, None
    yield swing(ref, 0.1, speed=(0.5, 4.9), tau=0.06), 0.05, None
    yield SwingSegment(0.1, 0.4, 1e-3, c), 0.05, None          # a follow-through cut short


def test_every_refusal_kind_gives_the_reference_verdict_and_detail(arm):
    fast, ref = _pair(arm)
    kinds = set()
    for segment, now, expected in _refusals(ref):
        got = fast.submit_message(_message(segment), 7, now)
        want = ref.submit(segment, now)
        assert got.verdict is want.verdict, (segment, got, want)
        assert got.detail == want.detail
        if expected is not None:
            assert got.verdict is expected, (got, expected)
        kinds.add(got.verdict)
        fast, ref = _pair(arm)                                # each against the start hold
    assert len(kinds) >= 6, kinds
    assert Verdict.ACCEPTED in kinds and len(kinds - {Verdict.ACCEPTED, Verdict.NOT_FINITE,
                                                      Verdict.BAD_TIMING,
                                                      Verdict.DISCONTINUOUS}) >= 2


def test_mutated_coefficients_give_the_reference_verdicts(arm):
    """2000 swings with random coefficients, times and follow-throughs (most refused, for
    all sorts of reasons): the same verdict every time."""
    rng = np.random.default_rng(16)
    fast, ref = _pair(arm)
    base = swing(ref.reference(0.1), 0.1)
    seen = set()
    for _ in range(2000):
        c = base.coefficients.copy()
        c[:, 3:] *= rng.choice([0.0, 0.5, 1.0, 1.5, 3.0, -1.0, 1e6], size=(2, 2))
        t_star = 0.1 + rng.choice([0.05, 0.3, 0.6, 2.0])
        T = float(rng.choice([1e-3, 0.05, 0.4, 1.0, 3.0]))
        segment = SwingSegment(0.1, t_star, T, c)
        got = fast.submit_message(_message(segment), 7, 0.05)
        want = ref.submit(segment, 0.05)
        assert got.verdict is want.verdict, (segment, got, want)
        seen.add(got.verdict)
        if got.ok:
            fast, ref = _pair(arm)
    assert fast.disagreements == 0
    assert len(seen) >= 4, seen


def test_compiled_reference_at_equals_motion_at_bit_for_bit(arm):
    rng = np.random.default_rng(5)
    motions = [hold(0.3, START), rest_motion(0.2, START, np.array([1.0, -2.0]),
                                             np.array([3.0, 4.0]), 0.4),
               swing((START, np.zeros(2), np.zeros(2)), 0.1).motion()]
    out = np.empty((3, 2))
    for motion in motions:
        arrays = (motion.t0, motion.breaks, np.ascontiguousarray(motion.coefficients),
                  motion.hold_angle)
        for t in rng.uniform(-0.5, 2.0, 500):
            _reference_at(*arrays, t, out)
            expected = motion.at(t)[:3]
            assert all(np.array_equal(out[q], expected[q]) for q in range(3)), (t, motion)


@pytest.mark.parametrize("duration", [0.05, 0.2, 1.0])
def test_compiled_motion_check_equals_check_motion(arm, duration):
    """Rest motions (the watchdog's) and a hold: `check_motion_arrays` gives `check_motion`'s
    verdict (several of them pass, several break a limit)."""
    limits = SafetyLimits.from_arm(arm)
    config = limits_config(limits, _kernel_parameters(arm.planar))
    rng = np.random.default_rng(int(duration * 100))
    out = np.empty(OUT)
    verdicts = set()
    for _ in range(100):
        motion = rest_motion(rng.uniform(0, 1), START + rng.normal(0, 0.3, 2),
                             rng.normal(0, 2.0, 2), rng.normal(0, 20.0, 2), duration)
        got = Verdict(check_motion_arrays(*_arrays(motion), config, out))
        assert got is check_motion(arm, motion, limits).verdict
        verdicts.add(got)
    assert Verdict(check_motion_arrays(*_arrays(hold(0.1, START)), config, out)) is \
        check_motion(arm, hold(0.1, START), limits).verdict is Verdict.ACCEPTED
    assert len(verdicts) >= 2 or duration >= 1.0


def _segments(rng, base, n):
    """n swings mutated as the 2000-mutant test does (all kinds: cut short, overflowing)."""
    for _ in range(n):
        c = base.coefficients.copy()
        c[:, 3:] *= rng.choice([0.0, 0.5, 1.0, 1.5, 3.0, -1.0, 1e6, 1e200], size=(2, 2))
        c[:, 1:3] *= rng.choice([0.0, 1.0, 2.0, -1.0], size=(2, 2))
        yield SwingSegment(0.1, 0.1 + rng.choice([0.05, 0.3, 0.6, 2.0]), float(rng.choice(
            [1e-3, 0.05, 0.4, 1.0, 3.0, 1e-300, 1e300])), c)


def test_compiled_motion_arrays_equal_swing_segment_motion_bit_for_bit(arm):
    """`segment_motion_arrays` gives `SwingSegment.motion()`'s breaks, coefficients and
    hold, bit for bit (NaN where it has NaN), on 3000 mutated swings and the bench's stream."""
    rng = np.random.default_rng(77)
    ex = Executor(arm, SafetyLimits.from_arm(arm), np.asarray(START))
    planner = SwingStream(arm, HOME, AWAY, motion=hold(0.0, np.asarray(HOME)))
    stream = [planner.next(0.01 * k) for k in range(50)]
    stops = stop_magnitudes()
    breaks, coefficients, end = np.empty(MOTION_BREAKS), np.empty((MOTION_PIECES, 2, 5)), \
        np.empty(2)
    sizes = set()
    for segment in [*_segments(rng, swing(ex.reference(0.1), 0.1), 3000), *stream]:
        body = np.array([segment.t_a, segment.t_star, segment.follow_through,
                         *segment.coefficients.reshape(-1)])
        k = segment_motion_arrays(body, stops, breaks, coefficients, end)
        want = segment.motion()
        for got, expected in ((breaks[:k + 1], want.breaks), (coefficients[:k],
                              want.coefficients), (end, want.hold_angle)):
            assert got.shape == expected.shape, (segment, got, expected)
            assert np.array_equal(got, expected, equal_nan=True), (segment, got, expected)
        sizes.add(k)
    assert len(sizes) >= 4, sizes                       # cut at T_f after 0 ... 5 stop pieces


def test_the_fast_path_installs_the_motion_of_swing_segment_motion(arm):
    """An accepted message installs a `Motion` equal to `SwingSegment.motion()` (its own
    arrays, not the kernel's reused buffers)."""
    fast, _ = _pair(arm)
    segment = swing(fast.reference(0.1), 0.1)
    assert fast.submit_message(_message(segment), 7, 0.05).ok
    installed, want = fast._motion_at(0.2), segment.motion()
    assert installed.t0 == want.t0
    for a, b in ((installed.breaks, want.breaks), (installed.coefficients, want.coefficients),
                 (installed.hold_angle, want.hold_angle)):
        assert np.array_equal(a, b) and a.dtype == b.dtype
        assert not any(np.shares_memory(a, buf) for buf in fast._motion)
