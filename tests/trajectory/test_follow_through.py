"""The follow-through law (`wambat.trajectory.follow_through`): rest within the limits,
continuous at t*, as short as ruckig's time-optimal stop, travel and extremes in closed form."""

from __future__ import annotations

import numpy as np
import pytest
import ruckig

from wambat.config import JointLimits
from wambat.errors import InputError
from wambat.trajectory.dense_check import dense_check
from wambat.trajectory.follow_through import (
    JointStop,
    follow_through,
    magnitudes,
    scalar_phases,
    scalar_reason,
    stop_phases,
    stop_pieces,
    stop_reasons,
)

J1 = JointLimits((-0.35, 3.57), (-1.6, 1.6), (-8.0, 8.0), (-100.0, 100.0), (-84.0, 84.0))
J2 = JointLimits((-0.9, 2.9077), (-5.0, 5.0), (-60.0, 60.0), (-800.0, 800.0), (-27.0, 27.0))


def _states(rng, n, limits, fraction=0.999):
    """n random states (θ, ω, α) inside `limits` (α up to `fraction` of Ψ)."""
    v = rng.uniform(*limits.velocity, n) * fraction
    a = rng.uniform(*limits.acceleration, n) * fraction
    theta = rng.uniform(*limits.angle, n)
    return theta, v, a


def _ruckig_stop_time(velocity, acceleration, limits):
    """Ruckig's time-optimal duration to ω = α = 0 (its velocity interface), the reference."""
    otg, inp, out = ruckig.Ruckig(1), ruckig.InputParameter(1), ruckig.Trajectory(1)
    inp.control_interface = ruckig.ControlInterface.Velocity
    inp.current_position, inp.current_velocity = [0.0], [velocity]
    inp.current_acceleration = [acceleration]
    inp.target_velocity, inp.target_acceleration = [0.0], [0.0]
    A, J = magnitudes(limits)                       # the limits less the law's margin
    assert A == pytest.approx(limits.acceleration[1], rel=2e-6) and A < limits.acceleration[1]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [100.0], [A], [J]
    assert otg.calculate(inp, out) == ruckig.Result.Working
    return out.duration


@pytest.mark.parametrize("limits", [J1, J2])
def test_stop_is_as_short_as_ruckigs_time_optimal_stop(limits):
    rng = np.random.default_rng(1)
    theta, v, a = _states(rng, 60, limits)
    ph = stop_phases(theta, v, a, *magnitudes(limits))
    reference = np.array([_ruckig_stop_time(x, y, limits) for x, y in zip(v, a, strict=True)])
    assert np.allclose(ph.duration, reference, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("limits", [J1, J2])
def test_stop_reaches_rest_within_limits_on_dense_samples(limits):
    rng = np.random.default_rng(2)
    theta, v, a = _states(rng, 40, limits)
    theta = np.full_like(theta, 0.5 * sum(limits.angle))       # far from the stops
    wide = JointLimits((-50.0, 50.0), (-50.0, 50.0), limits.acceleration, limits.jerk,
                       limits.torque)
    for x, y, z in zip(theta, v, a, strict=True):
        stop = JointStop.of(x, y, z, limits)
        if stop.duration == 0.0:
            continue
        start = stop.sample(0.0)
        assert np.allclose([float(s) for s in start], [x, y, z], atol=1e-12)   # continuous
        end = stop.sample(stop.duration)
        assert abs(float(end[1])) < 1e-9 and abs(float(end[2])) < 1e-9        # at rest
        # the referee's parabola fit around a corner of the acceleration (a phase break at
        # ±A) overshoots by up to 1.1e-6 rad/s² (of 60); the samples themselves stay within 1e-9
        report = dense_check(stop, wide, tol=1e-5)
        assert report.ok, {k: float(v.violation) for k, v in report.limits.items()}
        s = np.linspace(0.0, stop.duration, 4001)
        angle, velocity, acceleration = stop.sample(s)
        assert np.all(np.abs(acceleration) <= limits.acceleration[1] + 1e-9)
        assert np.all(np.abs(stop.jerk(s)) <= limits.jerk[1] + 1e-9)
        assert np.all(np.abs(np.diff(angle)) < 1e-3)                            # no jumps
        assert np.all(np.abs(np.diff(velocity)) < 1e-2)
        assert np.all(np.abs(np.diff(acceleration)) <= limits.jerk[1] * s[1] * (1 + 1e-9))
        ph = stop_phases(x, y, z, *magnitudes(limits))       # closed form
        assert abs(float(ph.stop_angle) - angle[-1]) < 1e-12
        assert abs(stop.travel - (angle[-1] - x)) < 1e-12
        assert float(ph.velocity_max) >= velocity.max() - 1e-12
        assert float(ph.velocity_max) <= velocity.max() + 1e-6
        assert float(ph.velocity_min) <= velocity.min() + 1e-12
        assert float(ph.velocity_min) >= velocity.min() - 1e-6
        assert float(ph.angle_max) >= angle.max() - 1e-12
        assert float(ph.angle_max) <= angle.max() + 1e-6
        assert float(ph.angle_min) <= angle.min() + 1e-12
        assert float(ph.angle_min) >= angle.min() - 1e-6


def test_velocity_overshoot_of_the_measured_refusal_is_flagged():
    # the state the arm refused last session: J2 at −3.42 rad/s, still −51 rad/s² at t*:
    # bringing −51 rad/s² to zero at 800 rad/s³ alone adds 51²/1600 = 1.63 rad/s
    code, ph = stop_reasons(1.0, -3.42, -51.0, J2)
    assert int(code) == 2
    assert float(ph.velocity_min) == pytest.approx(-3.42 - 51.0**2 / 1600.0, rel=1e-6)
    code, _ = stop_reasons(1.0, -3.0, -51.0, J2)                   # 3 + 1.63 < 5: stops
    assert int(code) == 0


def test_angle_reasons_and_the_velocity_crossing_zero():
    # moving up fast near the upper stop: the stop travels past it
    code, ph = stop_reasons(2.85, 4.0, 0.0, J2)
    assert int(code) == 3 and float(ph.stop_angle) > J2.angle[1]
    # ω < 0 but α > 0 large: the velocity crosses zero, the angle's minimum is inside
    stop = JointStop.of(1.0, -0.5, 55.0, J2)
    angle = stop.sample(np.linspace(0.0, stop.duration, 20001))[0]
    ph = stop_phases(1.0, -0.5, 55.0, *magnitudes(J2))
    assert angle.min() < min(1.0, float(ph.stop_angle)) - 1e-4
    assert float(ph.angle_min) == pytest.approx(angle.min(), abs=1e-9)
    code, _ = stop_reasons(1.0, -0.5, 55.0, J2, angle_range=(float(ph.angle_min) + 1e-3, 2.9))
    assert int(code) == 3
    assert int(stop_reasons(1.0, 0.0, 61.0, J2)[0]) == 1          # α at t* beyond Ψ
    assert int(stop_reasons(np.nan, 0.0, 1.0, J2)[0]) == 4


def test_a_state_braking_beyond_psi_is_flagged_and_still_brought_to_rest():
    for v, a in ((1.0, -75.0), (-1.0, 75.0), (4.0, -70.0)):
        stop = JointStop.of(1.0, v, a, J2)
        s = np.linspace(0.0, stop.duration, 20001)
        angle, velocity, acceleration = stop.sample(s)
        assert abs(velocity[-1]) < 1e-9 and abs(acceleration[-1]) < 1e-9
        assert np.all(np.abs(acceleration) <= abs(a) + 1e-9)          # back towards Ψ at once
        assert np.all(np.abs(np.diff(velocity)) < 0.05) and abs(stop.travel) < 0.5
        assert int(stop_reasons(1.0, v, a, J2)[0]) == 1
        ph = stop_phases(1.0, v, a, *magnitudes(J2))
        assert float(ph.stop_angle) == pytest.approx(angle[-1], abs=1e-12)
        assert float(ph.duration) == pytest.approx(stop.duration, abs=1e-15)


def test_two_joints_share_breaks_and_match_each_joint():
    ft = follow_through([1.0, 2.0], [1.2, -3.0], [5.0, 40.0], (J1, J2))
    assert ft.ok and ft.why() == ""
    assert ft.duration == max(j.duration for j in ft.joints)
    for i in range(len(ft.coefficients)):
        lo, hi = ft.breaks[i], ft.breaks[i + 1]
        u = np.linspace(0.0, hi - lo, 7)
        for k in range(2):
            c = ft.coefficients[i, k]
            angle = c[0] + u * (c[1] + u * (c[2] + u * c[3]))
            assert np.allclose(angle, ft.joints[k].sample(lo + u)[0], atol=1e-12)
    assert np.allclose(ft.stop_angle, [j.stop_angle for j in ft.joints])
    bad = follow_through([1.0, 2.0], [1.2, -3.42], [5.0, -51.0], (J1, J2))
    assert not bad.ok and bad.reasons == (0, 2) and "J2" in bad.why()


def test_scalar_phases_equal_the_array_version():
    rng = np.random.default_rng(3)
    for limits in (J1, J2):
        _, v, a = _states(rng, 200, limits)
        A, J = magnitudes(limits)
        ph = stop_phases(0.0, v, a, A, J)
        for i in range(v.size):
            durations, jerks = scalar_phases(float(v[i]), float(a[i]), A, J)
            assert np.allclose(durations, ph.durations[i], rtol=0, atol=1e-15)
            assert jerks == tuple(ph.jerks[i].tolist())


def test_scalar_reason_equals_the_array_version():
    rng = np.random.default_rng(4)
    for limits in (J1, J2):
        theta, v, a = _states(rng, 300, limits, fraction=1.05)   # some beyond Ψ
        codes, ph = stop_reasons(theta, v, a, limits)
        assert set(codes.tolist()) >= {0, 1, 2, 3}
        for i in range(v.size):
            code, duration, stop, (v_lo, v_hi), (a_lo, a_hi) = scalar_reason(
                theta[i], v[i], a[i], limits)
            assert code == codes[i]
            assert np.allclose([duration, stop, v_lo, v_hi, a_lo, a_hi],
                               [ph.duration[i], ph.stop_angle[i], ph.velocity_min[i],
                                ph.velocity_max[i], ph.angle_min[i], ph.angle_max[i]],
                               rtol=0, atol=1e-12)
    assert scalar_reason(np.nan, 0.0, 0.0, J2)[0] == 4


def test_the_arm_sides_fast_pieces_equal_the_joint_stops_bit_for_bit():
    rng = np.random.default_rng(6)
    for _ in range(200):
        state = [rng.uniform(0.0, 2.0, 2), rng.uniform(-1.5, 1.5, 2) * [1.0, 3.0],
                 rng.uniform(-7.5, 7.5, 2) * [1.0, 7.0]]
        ft = follow_through(*state, (J1, J2))
        breaks, coefficients = stop_pieces(*(x.tolist() for x in state), (J1, J2))
        assert breaks == ft.breaks.tolist()
        assert np.array_equal(np.array(coefficients).reshape(-1, 2, 5), ft.coefficients)


def test_rest_state_needs_no_motion_and_bad_limits_are_refused():
    ft = follow_through([1.0, 2.0], [0.0, 0.0], [0.0, 0.0], (J1, J2))
    assert ft.duration == 0.0 and ft.ok and ft.coefficients.shape == (0, 2, 5)
    with pytest.raises(InputError, match="jerk"):
        JointStop.of(0.0, 1.0, 0.0, JointLimits((-1, 1), (-1, 1), (-1, 1), (0.0, 0.0), (-1, 1)))
