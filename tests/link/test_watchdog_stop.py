"""The watchdog's stop is the follow-through law, checked whole; a client cut off mid-swing at
many times leaves the arm at rest within every limit on the way (dense checks)."""

from __future__ import annotations

import socket
import struct
import time

import numpy as np
import pytest

from tests.link.helpers import KEY, START, swing
from wambat.config import JointLimits
from wambat.link.client import ArmClient
from wambat.link.executor import Executor
from wambat.link.protocol import Verdict
from wambat.link.safety import SafetyLimits, check_motion
from wambat.link.segment import arm_stop_limits, rest_motion, stop_motion
from wambat.link.server import ArmServer
from wambat.sim.link_backend import SimulatedWam
from wambat.trajectory.follow_through import JointStop, follow_through

DENSE_STEP = 2.5e-4      # [s] the executor's reference sampled this densely after each stop
SWINGS = (dict(speed=(1.0, 3.0), tau=0.35), dict(speed=(-0.8, -2.5), target=(0.4, 1.0),
                                                 tau=0.3),
          dict(speed=(0.6, 4.2), target=(0.7, 1.9), tau=0.4))
KILL_TIMES = 16          # per swing, spread over the swing and its follow-through


def _within(limits: SafetyLimits, angle, velocity, acceleration) -> bool:
    """Every sample (n, 2) inside the angle (joint stops), velocity, acceleration ranges."""
    ok = True
    for j, lim in enumerate(limits.joints):
        for values, (lo, hi) in ((angle, lim.angle), (velocity, lim.velocity),
                                 (acceleration, lim.acceleration)):
            ok &= bool(lo - limits.tol <= values[:, j].min()
                       and values[:, j].max() <= hi + limits.tol)
    return ok


def test_the_stop_motion_is_the_follow_through_law_of_the_state():
    """`stop_motion` equals the law's `follow_through` (built through `JointStop`, another
    path) from the same state, and lasts the slower joint's stop."""
    rng = np.random.default_rng(7)
    limits = arm_stop_limits()
    for _ in range(200):
        angle = rng.uniform(0.2, 1.5, 2)
        velocity, acceleration = rng.uniform(-3, 3, 2), rng.uniform(-5, 5, 2)
        motion = stop_motion(1.5, angle, velocity, acceleration)
        law = follow_through(angle, velocity, acceleration, limits)
        assert motion.t0 == 1.5
        np.testing.assert_allclose(motion.breaks, law.breaks, rtol=0, atol=1e-12)
        np.testing.assert_allclose(motion.coefficients, law.coefficients, rtol=0, atol=1e-12)
        np.testing.assert_allclose(motion.hold_angle, law.stop_angle, atol=1e-12)
        duration = max(JointStop.of(angle[k], velocity[k], acceleration[k], limits[k]).duration
                       for k in range(2))
        assert motion.duration == pytest.approx(duration, abs=1e-12)
        state = motion.at(1.5)
        np.testing.assert_allclose(state[0], angle, atol=1e-15)
        np.testing.assert_allclose(state[1], velocity, atol=1e-15)
        np.testing.assert_allclose(state[2], acceleration, atol=1e-15)


@pytest.mark.parametrize("shape", range(len(SWINGS)))
def test_stops_at_many_kill_times_rest_within_every_limit_by_dense_check(arm, shape):
    """A fast swing stopped at KILL_TIMES times over swing and follow-through: each stop
    continues the reference at the kill time, passes the dense referee (10 kHz, refined:
    angle within the joint stops, velocity, acceleration, jerk, torque), the reference
    sampled every 0.25 ms stays inside the limits and rests after the stop's end, which is
    no later than the plan's. Before t* the law's stop is taken (a new deceleration)."""
    limits = SafetyLimits.from_arm(arm)
    first = Executor(arm, limits, START)
    seg = swing(first.reference(0.0), 0.0, **SWINGS[shape])
    assert first.submit(seg, 0.0).ok, "the swing itself must pass"
    plan_end = first.end
    taken = 0
    for t in np.linspace(0.01, plan_end - 0.01, KILL_TIMES):
        ex = Executor(arm, limits, START)
        assert ex.submit(seg, 0.0).ok
        before = ex.reference(float(t))
        outcome = ex.stop(float(t))
        after = ex.reference(float(t))
        for b, a in zip(before, after, strict=True):
            np.testing.assert_allclose(a, b, atol=1e-12)             # continuous at t
        assert outcome.end <= plan_end + 1e-12
        motion = ex._pieces[-1]
        assert check_motion(arm, motion, limits, "dense").ok
        samples = np.arange(float(t), outcome.end + 0.05, DENSE_STEP)
        states = np.array([ex.reference(s) for s in samples])        # (n, 3, 2)
        assert _within(limits, states[:, 0], states[:, 1], states[:, 2])
        rest = samples > outcome.end
        assert np.abs(states[rest, 1:]).max() == 0.0
        if t < seg.t_star:
            assert not outcome.kept, outcome.reason
            taken += 1
    assert taken >= KILL_TIMES // 3


def _tight_jerk(arm) -> SafetyLimits:
    """The arm's limits with a jerk range 0.3 × the law's: a gentle motion to rest passes
    them, the law's stop from its middle does not."""
    base = SafetyLimits.from_arm(arm)
    return SafetyLimits(tuple(JointLimits(j.angle, j.velocity, j.acceleration,  # type: ignore
                                          (0.3 * j.jerk[0], 0.3 * j.jerk[1]), j.torque)
                              for j in base.joints))


def test_a_law_stop_that_fails_the_checks_keeps_the_running_motion(arm):
    """Limits whose jerk range is tighter than the law's (config) one: a gentle motion to rest
    passes them, the law's stop from its middle does not (JERK), so the running motion,
    checked and ending at rest, is kept (the fallback), and the reason is given."""
    limits = _tight_jerk(arm)
    ex = Executor(arm, limits, START)
    gentle = rest_motion(0.0, START, np.array([0.3, 0.5]), np.zeros(2), 2.0)
    assert check_motion(arm, gentle, limits).ok
    ex._install(gentle)                         # as if accepted: checked, ends at rest
    outcome = ex.stop(0.6)
    assert outcome.kept and "JERK" in outcome.reason
    assert outcome.end == gentle.end and ex._pieces[-1] is gentle and ex.stops == 0


def test_a_kept_running_motion_drops_the_segments_not_yet_started(arm):
    """The fallback keeps only the motion running at the stop's time: a segment accepted for
    a later t_a (streams always hold one) is dropped, so nothing that has not started runs
    after the stop, and the outcome ends with the running motion, not the later one."""
    limits = _tight_jerk(arm)
    ex = Executor(arm, limits, START)
    gentle = rest_motion(0.0, START, np.array([0.3, 0.5]), np.zeros(2), 2.0)
    angle, velocity, acceleration, _ = gentle.at(1.0)
    pending = rest_motion(1.0, angle, velocity, acceleration, 1.5)
    assert check_motion(arm, gentle, limits).ok and check_motion(arm, pending, limits).ok
    ex._install(gentle)
    ex._install(pending)                        # accepted, starts at t = 1.0
    outcome = ex.stop(0.6)
    assert outcome.kept and "JERK" in outcome.reason
    assert ex._pieces == [gentle] and outcome.end == gentle.end
    assert np.array_equal(ex.reference(1.5)[0], gentle.at(1.5)[0])


def _cut_off(sock: socket.socket) -> None:
    """Close as a killed process's socket goes: at once, with a reset (SO_LINGER 0)."""
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
    sock.close()


CUTS = (0.03, 0.12, 0.22, 0.33, 0.5)    # [s] after t_a: mid-swing (t* − t_a = 0.35 s) and after
STEP = np.array([0.1, 0.2])             # [rad] each swing's travel


def test_clients_cut_off_mid_swing_at_many_times_the_arm_rests_within_limits(arm):
    """Over loopback, one server (watchdog 1 s: the disconnect stops the arm, not a stall):
    at each time of CUTS after a fast swing's t_a the client's connection is reset. Each time
    the server installs the law's stop at once (or keeps the running motion past t*), the
    stop passes the dense referee, and the commanded references and the simulated WAM's
    measured state stay within every limit throughout, at rest before the next swing."""
    with ArmServer(arm, SimulatedWam(arm, angle=START), KEY, watchdog=1.0) as server:
        for cut in CUTS:
            with server.lock:
                stops = server.stats.watchdog_stops
            client = ArmClient(server.address, KEY)
            status = client.sync()
            assert not np.any(status.velocity)
            t_a = client.arm_time() + 0.03
            side = 1.0 if CUTS.index(cut) % 2 == 0 else -1.0    # to and fro about START
            angle = np.array(status.angle)
            seg = swing((angle, np.zeros(2), np.zeros(2)), t_a, target=angle + side * STEP,
                        speed=side * np.array([1.0, 3.0]), tau=0.35)
            assert client.request(seg).verdict is Verdict.ACCEPTED
            deadline = time.monotonic() + 2.0
            while server.arm_time() < t_a + cut and time.monotonic() < deadline:
                time.sleep(0.002)
            _cut_off(client.sock)
            deadline = time.monotonic() + 2.0
            seen = False
            while time.monotonic() < deadline and not seen:
                with server.lock:
                    seen = server.stats.disconnects >= CUTS.index(cut) + 1
                    if seen:
                        motion, end = server.executor._pieces[-1], server.executor.end
                if not seen:
                    time.sleep(0.002)
            assert seen, f"the server did not see the cut at {cut} s within 2 s"
            assert check_motion(arm, motion, server.executor.limits, "dense").ok
            if cut < seg.tau - 0.05:
                with server.lock:
                    assert server.stats.watchdog_stops == stops + 1
                assert end < seg.motion().end                      # sooner than the plan's
            while server.arm_time() < end + 0.15 and time.monotonic() < deadline + 2.0:
                time.sleep(0.01)
        limits = server.executor.limits
    h = server.backend.history()
    assert _within(limits, h["ref_angle"], h["ref_velocity"], h["ref_acceleration"])
    for j, lim in enumerate(limits.joints):
        assert lim.angle[0] <= h["angle"][:, j].min() and h["angle"][:, j].max() <= lim.angle[1]
        assert np.abs(h["velocity"][:, j]).max() <= lim.velocity[1]
        assert np.abs(h["torque"][:, j]).max() <= lim.torque[1]
    assert np.abs(h["ref_velocity"][-10:]).max() == 0.0 and np.abs(h["velocity"][-1]).max() < 1e-2


def test_a_stop_that_raises_is_a_counted_fault_and_the_running_motion_runs_on(arm,
                                                                             monkeypatch):
    """Should the executor's stop ever raise, the server's watchdog counts a fault and falls
    back to the running motion (nothing later starts) instead of ending the thread."""
    with ArmServer(arm, SimulatedWam(arm, angle=START), KEY, watchdog=1.0) as server:
        ex = server.executor
        gentle = rest_motion(0.0, START, np.array([0.3, 0.5]), np.zeros(2), 2.0)

        def broken(t):
            raise RuntimeError("a stop that raises")

        with server.lock:
            faults = server.stats.faults
            ex._install(gentle)
            monkeypatch.setattr(ex, "stop", broken)
            server._watchdog_stop(0.5, "test")
            assert server.stats.faults == faults + 1 and ex._pieces == [gentle]
