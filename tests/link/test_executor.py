"""The executor: replacement from t_a, the watchdog's stop, and 60 s of simulated streaming."""

from __future__ import annotations

import numpy as np
import pytest

from tests.link.helpers import KEY, START, swing
from wambat.bench.link import AWAY, HOME, SwingStream
from wambat.link.executor import Executor
from wambat.link.protocol import Verdict, decode, encode
from wambat.link.safety import SafetyLimits, check_motion
from wambat.link.segment import hold
from wambat.sim.link_backend import SimulatedWam

PERIOD = 0.002


@pytest.fixture
def executor(arm):
    return Executor(arm, SafetyLimits.from_arm(arm), START)


def test_a_segment_replaces_the_running_motion_from_its_t_a(executor):
    first = swing(executor.reference(0.1), 0.1)
    assert executor.submit(first, 0.0).ok
    assert np.array_equal(executor.reference(0.05)[0], START)        # still holding
    assert np.allclose(executor.reference(0.2)[0], first.motion().state(0.2)[0])
    second = swing(executor.reference(0.25), 0.25, target=(0.65, 1.5), speed=(0.5, 1.5))
    assert executor.submit(second, 0.1).ok
    assert np.allclose(executor.reference(0.2)[0], first.motion().state(0.2)[0])
    assert np.allclose(executor.reference(0.4)[0], second.motion().state(0.4)[0])
    assert not np.allclose(executor.reference(0.4)[0], first.motion().state(0.4)[0])


def test_a_refused_segment_leaves_the_plan_untouched(executor):
    before = [executor.reference(t)[0] for t in (0.1, 0.5, 2.0)]
    bad = swing(executor.reference(0.1), 0.1, speed=(1.7, 2.5))    # ω1 at t* > 1.6 rad/s
    assert executor.submit(bad, 0.0).verdict is Verdict.VELOCITY
    after = [executor.reference(t)[0] for t in (0.1, 0.5, 2.0)]
    assert all(np.array_equal(b, a) for b, a in zip(before, after, strict=True))
    assert executor.accepted == 0


def test_watchdog_stop_from_mid_swing_is_within_limits_by_the_dense_referee(arm, executor):
    """Stops from many points of a fast swing: each passes the dense check (10 kHz, refined)
    at once, ends at rest, and comes to rest no later than the swing's own follow-through
    (which is kept after t*: it is the same law's stop, so no stop ends sooner)."""
    seg = swing(executor.reference(0.0), 0.0, speed=(1.0, 3.0), tau=0.35, follow=0.45)
    assert executor.submit(seg, 0.0).ok
    plan_end = executor.end
    limits = executor.limits
    stops = 0
    for t in np.linspace(0.02, plan_end - 0.02, 6):
        ex = Executor(arm, limits, START)
        assert ex.submit(seg, 0.0).ok
        outcome = ex.stop(float(t))
        assert outcome.end <= plan_end
        motion = ex._pieces[-1]
        assert outcome.kept == (motion.t0 == seg.t_a)
        assert check_motion(arm, motion, limits, "dense").ok
        stops += not outcome.kept
        if t > seg.t_star:      # the swing's follow-through is the time-optimal stop: kept
            assert outcome.kept
        _, velocity, acceleration = ex.reference(outcome.end + 0.01)
        assert np.allclose(velocity, 0.0, atol=1e-9) and np.allclose(acceleration, 0.0, atol=1e-9)
    assert stops >= 3                       # the stops before t* are new decelerations
    ex = Executor(arm, limits, START)
    assert ex.stop(1.0).duration == 0.0                                # at rest: a hold


def test_sixty_seconds_of_simulated_streaming_lose_and_reorder_nothing(arm):
    """60 s of arm time at 500 Hz, faster than real time, no sockets: a segment every 20
    ticks (25 Hz) through encode/decode into the executor, its reference read at every tick.
    Every segment is accepted in order and the reference stays within the limits; the
    simulated WAM tracks the first TRACKED_TICKS ticks within the limits too."""
    limits = SafetyLimits.from_arm(arm)
    backend = SimulatedWam(arm, angle=HOME)
    ex = Executor(arm, limits, HOME)
    planner = SwingStream(arm, HOME, AWAY, motion=hold(0.0, HOME))
    ticks, every, tracked = 30_000, 20, 2_500
    accepted, last = [], 0
    reference = np.empty((ticks, 2, 2))
    for k in range(ticks):
        t = k * PERIOD
        if k % every == 0:
            decoded = decode(KEY, encode(KEY, k + 1, planner.next(t)))
            assert decoded.sequence > last
            last = decoded.sequence
            result = ex.submit(decoded.content, t + PERIOD)
            assert result.ok, result.detail
            planner.accepted(decoded.content)
            accepted.append(decoded.sequence)
        angle, velocity, acceleration = ex.reference(t)
        ex.prune(t)
        reference[k] = angle, velocity
        if k < tracked:
            backend.command(t, angle, velocity, acceleration)
    assert len(accepted) == ticks // every and np.all(np.diff(accepted) > 0)
    h = backend.history()
    assert h["t"].size == tracked
    for j, lim in enumerate(limits.joints):
        for angles in (reference[:, 0, j], h["angle"][:, j]):
            assert lim.angle[0] <= angles.min() and angles.max() <= lim.angle[1]
        for speeds in (reference[:, 1, j], h["velocity"][:, j]):
            assert np.abs(speeds).max() <= lim.velocity[1]
    swing_size = np.ptp(reference[:, 0], axis=0)
    assert np.all(swing_size >= np.subtract(AWAY, HOME) - 1e-9)     # it really swung
    assert np.max(np.abs(h["angle"] - h["ref_angle"])) < 0.05        # and the arm followed
