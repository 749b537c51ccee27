"""The dense trajectory validator (the referee for every generator)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from wambat.config import JointLimits
from wambat.errors import InputError
from wambat.trajectory.dense_check import dense_check

LIMITS = JointLimits((-1.0, 1.0), (-5.0, 5.0), (-60.0, 60.0), (-800.0, 800.0), (-10.0, 10.0))


@dataclass(frozen=True)
class Sine:
    """θ(s) = A sin(w s + p): extremes known in closed form; no jerk method (finite diffs)."""

    A: np.ndarray
    w: float
    p: np.ndarray
    duration: float

    def sample(self, s):
        s = np.asarray(s, dtype=float)
        A = self.A[..., None] if s.ndim and np.ndim(self.A) else self.A
        p = self.p[..., None] if s.ndim and np.ndim(self.p) else self.p
        x = self.w * s + p
        return A * np.sin(x), A * self.w * np.cos(x), -A * self.w**2 * np.sin(x)

    jerk = None


def test_extremes_between_samples_are_found_to_1e_10():
    """A peak placed between samples (or just inside an end) is reported to 1e-10 with its
    time, although the plain samples miss it by up to A w² h²/8."""
    rng = np.random.default_rng(42)
    n = 2000
    A = rng.uniform(0.2, 0.9, n)
    w = 10.0          # one peak of sin in the interval
    duration = 0.2
    # the first peak of sin at s* = (π/2 − p)/w, spread over the whole interval
    s_star = rng.uniform(0.0, 0.9 * duration, n)
    s_star[:10] = [1e-6, 2e-5, 5e-5, 0.2 - 1e-6, 0.2 - 3e-5, 0.0, 0.2, 1e-9, 0.1, 0.05]
    p = np.pi / 2 - w * s_star
    report = dense_check(Sine(A, w, p, duration), LIMITS, rate_hz=10_000)
    angle = report.limits["angle"]
    inside = (s_star >= 0) & (s_star <= duration)
    assert np.max(np.abs(angle.max[inside] - A[inside])) < 1e-10
    assert np.max(np.abs(angle.t_max[inside] - s_star[inside])) < 1e-5
    velocity = report.limits["velocity"]
    # max of A w cos(x) over x ∈ [p, p + w T]: A w where a multiple of 2π is inside, else an end
    x0, x1 = p, p + w * duration
    crest = np.floor(x1 / (2 * np.pi)) * 2 * np.pi >= x0
    reference = np.where(crest, A * w, A * w * np.maximum(np.cos(x0), np.cos(x1)))
    assert np.max(np.abs(velocity.max - reference)) < 1e-9
    assert report.samples == 2001
    assert np.all(angle.violation == 0.0) and np.all(np.isnan(angle.t_violation))


def test_violation_size_and_time():
    """A sine beyond the angle limit reports violation A − 1 at its peak."""
    traj = Sine(np.array([1.25]), 10.0, np.array([0.3]), 0.4)
    report = dense_check(traj, LIMITS, rate_hz=20_000)
    angle = report.limits["angle"]
    assert angle.violation[0] == pytest.approx(0.25, abs=1e-12)
    assert angle.t_violation[0] == pytest.approx((np.pi / 2 - 0.3) / 10.0, abs=1e-6)
    assert not report.ok[0]
    # the jerk 1.25·10³ (finite differences) exceeds 800 by more than anything else
    assert report.worst() == ("jerk", pytest.approx(450.0, rel=1e-4))
    # acceleration 125 > 60 as well
    assert report.limits["acceleration"].violation[0] == pytest.approx(125 - 60, abs=1e-9)


def test_jerk_by_finite_differences_and_torque_callback():
    """Without .jerk the jerk comes from finite differences (≈ A w³); torque via a callback."""
    traj = Sine(np.array([0.5]), 20.0, np.array([0.0]), 0.5)
    report = dense_check(traj, LIMITS, rate_hz=50_000,
                      torque=lambda s, a, v, acc: 3.0 * acc / 60.0 + 9.0)
    jerk = report.limits["jerk"]
    assert jerk.max[0] == pytest.approx(0.5 * 20.0**3, rel=1e-5)
    torque = report.limits["torque"]
    assert torque.max[0] == pytest.approx(9.0 + 3.0 * 0.5 * 400 / 60.0, rel=1e-6)
    assert torque.violation[0] == pytest.approx(9.0 + 10.0 - 10.0, rel=1e-6)


def test_rate_below_10_khz_is_refused():
    with pytest.raises(InputError, match="rate_hz = 5000.0 must be >= 10000"):
        dense_check(Sine(np.array([0.5]), 1.0, np.array([0.0]), 0.1), LIMITS, rate_hz=5000.0)
