"""The arm side's checks: exact extremes against dense sampling, each refusal with its reason."""

from __future__ import annotations

import numpy as np
import pytest

from tests.link.helpers import START, swing
from wambat.link.protocol import Verdict
from wambat.link.safety import (
    SafetyLimits,
    _exact_ranges,
    _tick_times,
    _torques,
    check_motion,
    check_segment,
)
from wambat.link.safety_kernel import planar_parameters, ranges_and_torques
from wambat.link.segment import Motion, SwingSegment, rest_coefficients

REST = (START, np.zeros(2), np.zeros(2))


@pytest.fixture(scope="module")
def limits(arm):
    return SafetyLimits.from_arm(arm)


def test_rest_quartic_matches_a_linear_solve_and_ends_at_rest():
    rng = np.random.default_rng(42)
    for _ in range(20):
        theta, omega, psi = rng.normal(size=3)
        T = rng.uniform(0.05, 2.0)
        c = rest_coefficients(theta, omega, psi, T)
        A = np.array([[3 * T**2, 4 * T**3], [6 * T, 12 * T**2]])   # θ̇(T) = θ̈(T) = 0
        c34 = np.linalg.solve(A, [-omega - psi * T, -psi])
        assert np.allclose(c[3:], c34, rtol=1e-12, atol=1e-12)
        assert np.allclose(c[:3], [theta, omega, psi / 2])


def test_segment_motion_is_continuous_at_t_star_and_ends_at_rest():
    seg = swing(REST, 0.0)
    m = seg.motion()
    eps = 1e-9
    before = m.state(np.array([seg.t_star - eps]))
    after = m.state(np.array([seg.t_star + eps]))
    for b, a in zip(before[:3], after[:3], strict=True):
        assert np.allclose(b, a, atol=1e-6)
    end = m.state(np.array([m.end, m.end + 1.0]))
    assert np.allclose(end[1], 0.0, atol=1e-12) and np.allclose(end[2], 0.0, atol=1e-10)
    assert np.allclose(end[0][:, 0], end[0][:, 1])


def test_exact_extremes_bound_dense_samples_tightly():
    """Over random swings, the eigenvalue extremes are ≥ every sample (5·10⁴ per swing, and
    both sides of each break) and within 1e-6 of the sampled extremes."""
    rng = np.random.default_rng(7)
    for _ in range(10):
        seg = swing(REST, 0.0, target=START + rng.uniform(-0.5, 0.5, 2),
                    speed=rng.uniform(-3, 3, 2) * [0.5, 1.5], tau=rng.uniform(0.1, 0.6),
                    follow=rng.uniform(0.1, 1.0))
        m = seg.motion()
        lo, hi = _exact_ranges(m)
        breaks = m.t0 + m.breaks
        times = np.sort(np.concatenate([np.linspace(m.t0, m.end, 50_001), breaks,
                                        breaks - 1e-12]))    # both sides of each break
        samples = m.state(times)
        for q, values in enumerate(samples):
            assert np.all(values.max(axis=1) <= hi[q] + 1e-9)
            assert np.all(values.min(axis=1) >= lo[q] - 1e-9)
            scale = 1e-6 * max(1.0, np.max(np.abs(values)))
            assert np.allclose(values.max(axis=1), hi[q], atol=scale)
            assert np.allclose(values.min(axis=1), lo[q], atol=scale)


def test_all_three_methods_agree(arm, limits):
    """The compiled default, the NumPy eigenvalue method and the dense referee give the same
    verdicts; compiled and NumPy extremes and torques agree to rounding."""
    rng = np.random.default_rng(3)
    verdicts = []
    for _ in range(8):
        seg = swing(REST, 0.0, target=START + rng.uniform(-0.6, 0.6, 2),
                    speed=rng.uniform(-2.5, 2.5, 2) * [1.0, 3.0], tau=rng.uniform(0.15, 0.5))
        m = seg.motion()
        verdict = check_motion(arm, m, limits, "compiled").verdict
        assert check_motion(arm, m, limits, "numpy").verdict is verdict
        assert check_motion(arm, m, limits, "dense").verdict is verdict
        verdicts.append(verdict)
        times = _tick_times(m, limits.period)
        lo, hi = ranges_and_torques(m.coefficients, m.breaks, times - m.t0,
                                    planar_parameters(arm.planar), np.array(limits.armature),
                                    np.array(limits.viscous))
        lo_np, hi_np = _exact_ranges(m)
        tau = _torques(arm, m, limits, times)
        scale = 1e-12 * (1.0 + np.abs(hi))
        assert np.all(np.abs(lo[:4] - lo_np) <= scale[:4]) and np.all(np.abs(hi[:4] - hi_np)
                                                                      <= scale[:4])
        assert np.allclose(lo[4], tau.min(axis=0), rtol=1e-12, atol=1e-9)
        assert np.allclose(hi[4], tau.max(axis=0), rtol=1e-12, atol=1e-9)
    assert Verdict.ACCEPTED in verdicts and len(set(verdicts)) > 1


@pytest.mark.parametrize("change, verdict", [
    (dict(speed=(1.7, 2.5)), Verdict.VELOCITY),                    # ω1 at t* > 1.6 rad/s
    (dict(target=(-0.38, 1.4), speed=(0.0, 0.0), tau=1.2), Verdict.ANGLE),  # WAM J2's stop
    (dict(speed=(0.0, 0.0)), Verdict.ACCELERATION),                # J1 brakes at 13.3 rad/s²
    (dict(tau=0.2), Verdict.JERK),
    (dict(target=(0.6, 2.8), speed=(0.8, 3.0), tau=0.6), Verdict.ANGLE),  # J2's stop runs
    # past its range (the follow-through law from 3 rad/s near J2's stop at 2.9077 rad)
])
def test_out_of_limit_segments_are_refused_with_their_reason(arm, limits, change, verdict):
    result = check_segment(arm, swing(REST, 0.1, **change), REST, 0.0, limits)
    assert result.verdict is verdict and "outside" in result.detail


def test_too_short_a_follow_through_is_refused_not_at_rest(arm, limits):
    result = check_segment(arm, swing(REST, 0.1, follow=0.15), REST, 0.0, limits)
    assert result.verdict is Verdict.NOT_AT_REST


def test_the_wam_stop_cuts_the_papers_range(limits):
    """Φ1 = [−0.429, 3.571] (paper) reaches below the URDF's stop of WAM J2 (−0.3476)."""
    assert limits.joints[0].angle[0] == pytest.approx(-0.34757, abs=1e-5)


def test_jerk_and_torque_limits_refuse(arm, limits):
    seg = swing(REST, 0.1)
    assert check_segment(arm, seg, REST, 0.0, limits).ok
    tight = SafetyLimits(tuple(type(j)(j.angle, j.velocity, j.acceleration, (-10.0, 10.0),
                                       j.torque) for j in limits.joints))
    assert check_segment(arm, seg, REST, 0.0, tight).verdict is Verdict.JERK
    weak = SafetyLimits(tuple(type(j)(j.angle, j.velocity, j.acceleration, j.jerk, (-5.0, 5.0))
                              for j in limits.joints))
    result = check_segment(arm, seg, REST, 0.0, weak)
    assert result.verdict is Verdict.TORQUE and "torque" in result.detail


def test_bad_numbers_timing_and_discontinuity_are_refused(arm, limits):
    good = swing(REST, 0.1)
    nan = good.coefficients.copy()
    nan[1, 3] = np.nan
    cases = {
        Verdict.NOT_FINITE: SwingSegment(0.1, 0.4, 0.5, nan),
        Verdict.BAD_TIMING: SwingSegment(0.1, 0.1, 0.5, good.coefficients),
    }
    for verdict, seg in cases.items():
        assert check_segment(arm, seg, REST, 0.0, limits).verdict is verdict
    assert check_segment(arm, good, REST, 0.2, limits).verdict is Verdict.BAD_TIMING  # late
    assert check_segment(arm, good, REST, -5.0, limits).verdict is Verdict.BAD_TIMING  # far
    moved = (START + [1e-3, 0.0], np.zeros(2), np.zeros(2))
    result = check_segment(arm, good, moved, 0.0, limits)
    assert result.verdict is Verdict.DISCONTINUOUS and "angle" in result.detail


def test_a_motion_that_does_not_end_at_rest_is_refused(arm, limits):
    seg = swing(REST, 0.0)
    c = seg.coefficients[None]                                    # the swing alone, no stop
    motion = Motion(0.0, np.array([0.0, seg.tau]), c, seg.motion().state(seg.tau)[0])
    result = check_motion(arm, motion, limits)
    assert result.verdict is Verdict.NOT_AT_REST and "at the end" in result.detail


def test_drive_torques_match_pinocchio(arm, limits):
    """The torque the check uses, against Pinocchio's RNEA on the URDF (independent code)."""
    seg = swing(REST, 0.0)
    m = seg.motion()
    times = np.linspace(0.0, m.end, 7)
    angle, velocity, acceleration, _ = (v.T for v in m.state(times))
    tau = _torques(arm, m, limits, times)
    ref = np.array([arm.reference.inverse_dynamics(angle[i], velocity[i], acceleration[i])
                    for i in range(len(times))])
    ref += np.asarray(limits.armature) * acceleration + np.asarray(limits.viscous) * velocity
    assert np.allclose(tau, ref, atol=1e-9)


@pytest.mark.parametrize("method", ["compiled", "numpy", "dense"])
def test_huge_finite_coefficients_overflowing_to_nan_are_refused(arm, limits, method):
    """Finite but enormous coefficients overflow (inf − inf = NaN) inside the check: a NaN
    extreme must fail the limits, never pass them."""
    c = np.array([[START[0], 0.0, 0.0, 1e300, -1e300], [START[1], 0.0, 0.0, 1e300, 1e300]])
    motion = SwingSegment(0.0, 0.3, 0.4, c).motion()
    with np.errstate(all="ignore"):
        assert check_motion(arm, motion, limits, method).verdict is not Verdict.ACCEPTED
