"""The controller's reference (`wambat.sim.tracking`): the switch at t_a, the follow-through
after t*, the feed-forward's sample time, and the tracking they give the simulated arm."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from wambat.model.arm.drives import CONTROL_PERIOD, DRIVE_VISCOUS_FRICTION
from wambat.sim.arm import ArmTruth, JointReference, SimulatedArm
from wambat.sim.tracking import (
    feedforward_time,
    follow_through,
    swing_reference,
    switch_time,
)
from wambat.trajectory.follow_through import JointStop


@dataclass(frozen=True)
class _Swing:
    """Both joints from rest at `a` on [t_start, t_end] by φ = a + c s³ (s = t − t_start):
    it ends fast and still accelerating, as a batting swing does."""

    t_start: float
    t_end: float
    a: np.ndarray
    c: np.ndarray

    def sample(self, t):
        s = np.clip(np.asarray(t, dtype=float), self.t_start, self.t_end)[..., None] \
            - self.t_start
        return self.a + self.c * s**3, 3.0 * self.c * s**2, 6.0 * self.c * s


def _swing(t_start=0.1, duration=0.25, end_velocity=(1.2, -4.0)):
    c = np.asarray(end_velocity) / (3.0 * duration**2)
    return _Swing(t_start, t_start + duration, np.array([0.1, 1.9]), c)


def test_follow_through_is_the_law_continuous_and_within_the_limits(arm):
    """Angle, velocity and acceleration continuous at t*; the angle is the integral of the
    velocity (trapezoid rule, 20 µs samples) and the velocity's slope the acceleration; each
    joint at rest at the law's stopping angle after its stop, acceleration and jerk within
    the configured limits; the same values as `trajectory.follow_through.JointStop`."""
    phi0, w0, a0 = np.array([0.4, 1.2]), np.array([1.5, -4.5]), np.array([3.0, -20.0])
    s = np.arange(0.0, 0.4, 2e-5)
    refs = [follow_through(x, phi0, w0, a0, arm.limits) for x in s]
    phi = np.array([r.angle for r in refs])
    w = np.array([r.velocity for r in refs])
    alpha = np.array([r.acceleration for r in refs])
    np.testing.assert_allclose(phi[0], phi0)
    np.testing.assert_allclose(w[0], w0)
    np.testing.assert_allclose(alpha[0], a0)
    integral = phi0 + np.concatenate([[[0.0, 0.0]], np.cumsum(
        0.5 * (w[1:] + w[:-1]) * np.diff(s)[:, None], axis=0)])
    np.testing.assert_allclose(phi, integral, atol=1e-8)
    slope = np.diff(w, axis=0) / np.diff(s)[:, None]
    gap = np.abs(slope - 0.5 * (alpha[1:] + alpha[:-1]))
    assert np.mean(gap < 1e-6) > 0.99                      # all but samples across a break
    assert np.all(gap <= 800.0 * 2e-5)                     # there: at most J Δs
    for j in range(2):
        lim = arm.limits[j]
        stop = JointStop.of(phi0[j], w0[j], a0[j], lim)
        after = s > stop.duration + 1e-4
        assert after.any() and np.all(w[after, j] == 0.0) and np.all(alpha[after, j] == 0.0)
        np.testing.assert_allclose(phi[-1, j], stop.stop_angle, atol=1e-12)
        assert np.all(np.abs(alpha[:, j]) <= lim.acceleration[1] + 1e-9)
        jerk = np.diff(alpha[:, j]) / np.diff(s)
        assert np.all(np.abs(jerk) <= lim.jerk[1] * (1 + 1e-9))


def test_swing_reference_hold_swing_and_follow_through(arm):
    """No swing: the rest pose; on the swing: its samples; after t*: the follow-through law
    from the swing's end state (φ*, ω*, α*) within the configured limits."""
    hold = np.array([0.0, 1.6])
    ref = swing_reference(0.3, None, hold, arm.limits)
    np.testing.assert_allclose(ref.angle, hold)
    np.testing.assert_allclose(ref.velocity, 0.0)
    sw = _swing()
    q, qd, qdd = sw.sample(np.array(0.2))
    ref = swing_reference(0.2, sw, hold, arm.limits)
    np.testing.assert_allclose(ref.angle, q)
    np.testing.assert_allclose(ref.velocity, qd)
    np.testing.assert_allclose(ref.acceleration, qdd)
    q, qd, qdd = sw.sample(np.array(sw.t_end))
    late = swing_reference(sw.t_end + 0.05, sw, hold, arm.limits)
    for j in range(2):
        expected = JointStop.of(q[j], qd[j], qdd[j], arm.limits[j]).state_at(0.05)
        assert (late.angle[j], late.velocity[j], late.acceleration[j]) == \
            pytest.approx(expected[:3], abs=1e-12)


def test_feedforward_time_and_switch_time():
    sw = _swing()
    dt = CONTROL_PERIOD
    assert feedforward_time(0.2, dt, sw) == pytest.approx(0.2 + dt / 2)
    assert feedforward_time(0.2, dt, None) == pytest.approx(0.2 + dt / 2)
    t = sw.t_end - 0.0003  # the tick that holds t*: the middle of [t, t*]
    assert feedforward_time(t, dt, sw) == pytest.approx(t + 0.00015)
    assert feedforward_time(sw.t_end + 0.001, dt, sw) == pytest.approx(sw.t_end + 0.002)
    assert switch_time(0.0990, sw) == sw.t_start      # arrived before t_a: waits for it
    assert switch_time(0.1013, sw) == 0.1013          # arrived late: switched in at once


def _run(sim, sw, hold, limits, t_end, ahead=True):
    rows, t = [], 0.0
    while t < t_end - 1e-12:
        ref = swing_reference(t, sw, hold, limits)
        ff = swing_reference(feedforward_time(t, sim.control_period, sw), sw, hold, limits)
        st = sim.step(ref, ff if ahead else None)
        rows.append((t, st))
        t += sim.control_period
    return rows


def test_exact_model_tracks_the_swing_and_its_end_to_micro_radians(arm):
    """Controller model = the true arm (no perturbation, friction fed forward): the swing, t*
    and the coast are tracked within 0.05 mrad and 1 mrad/s; the braking (whose stop steps the
    acceleration inside a tick) within 1 mrad and 0.1 rad/s; never saturating. The old
    reference (the batting pose at rest from t*) saturated at once."""
    sw, hold = _swing(), np.array([0.1, 1.9])
    sim = SimulatedArm(arm, ArmTruth(), angle=hold)
    rows = _run(sim, sw, hold, arm.limits, sw.t_end + 0.15)
    for t, st in rows:
        ref = swing_reference(t + sim.control_period, sw, hold, arm.limits)
        strict = t + sim.control_period <= sw.t_end
        assert np.max(np.abs(ref.angle - st.angle)) < (5e-5 if strict else 1e-3), t
        assert np.max(np.abs(ref.velocity - st.velocity)) < (1e-3 if strict else 0.1), t
        assert not np.any(st.saturated), t
    old = SimulatedArm(arm, ArmTruth(), angle=hold)
    t, saturated = 0.0, False
    while t < sw.t_end + 0.01:
        ref = swing_reference(t, sw, hold, arm.limits) if t <= sw.t_end else \
            JointReference(sw.sample(np.array(sw.t_end))[0])
        saturated |= bool(np.any(old.step(ref).saturated))
        t += old.control_period
    assert saturated


def test_nominal_friction_is_fed_forward_not_the_true_one(arm):
    """τ_ff carries the drives' nominal b₀ ω_r whatever the true b; with b = 1.2 b₀ the arm
    lags by far less than with no friction in the feed-forward."""
    ref = JointReference(np.array([0.3, 1.5]), np.array([1.0, -3.0]), np.array([2.0, 10.0]))
    nominal = SimulatedArm(arm).feedforward(ref)
    heavy = SimulatedArm(arm, ArmTruth(viscous_friction=(0.94, 0.28))).feedforward(ref)
    np.testing.assert_allclose(heavy, nominal)
    none = SimulatedArm(arm, ArmTruth(nominal_viscous_friction=(0.0, 0.0))).feedforward(ref)
    np.testing.assert_allclose(nominal - none, np.asarray(DRIVE_VISCOUS_FRICTION) * ref.velocity)

    sw, hold = _swing(), np.array([0.1, 1.9])
    truth = {"fed forward": ArmTruth(viscous_friction=(0.94, 0.28)),
             "unmodelled": ArmTruth(viscous_friction=(0.94, 0.28),
                                    nominal_viscous_friction=(0.0, 0.0))}
    lag = {}
    for name, tr in truth.items():
        rows = _run(SimulatedArm(arm, tr, angle=hold), sw, hold, arm.limits, sw.t_end)
        lag[name] = max(float(np.max(np.abs(st.tracking_error))) for _, st in rows)
    assert lag["fed forward"] < 0.3 * lag["unmodelled"]
