"""Time-optimal ready motions with toppra (wambat.trajectory.ready), checked densely."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from wambat.errors import InputError
from wambat.trajectory.ready import ReadySettings, ready_motion

REST = np.array([1.5, 0.0])      # upper arm vertical-ish, forearm straight
TARGET = np.array([0.3, 2.0])    # a swing's start pose



def test_straight_line_respects_limits_and_ends_at_target(arm):
    """Along the straight joint line every limit holds on a 10 kHz grid within the 5 %
    margin given to toppra (use ≤ 0.95 · 1.005), some limit is nearly saturated (time
    optimal: use ≥ 0.94), and the motion ends at rest on the target."""
    motion = ready_motion(arm, REST, TARGET)
    uses = np.concatenate([motion.worst[k] for k in ("velocity", "acceleration", "torque")])
    assert np.max(uses) <= 0.95 * 1.005
    assert np.max(uses) >= 0.94
    assert motion.trajectory.ok
    assert motion.end_error < 1e-9
    q, qd, _ = motion.trajectory.sample(np.array([0.0, motion.duration]))
    assert np.allclose(q[:, 0], REST, atol=1e-12) and np.allclose(q[:, 1], TARGET, atol=1e-9)
    assert np.max(np.abs(qd)) < 1e-9
    # the path is the straight line: the direction of motion never changes
    t = np.linspace(0.0, motion.duration, 501)
    path = motion.trajectory.sample(t)[0].T
    frac = (path - REST) @ (TARGET - REST) / np.sum((TARGET - REST) ** 2)
    assert np.max(np.abs(path - REST - np.outer(frac, TARGET - REST))) < 1e-9
    assert np.all(np.diff(frac) >= -1e-12)


def test_torque_limit_binds_when_tightened(arm):
    """With J1's torque limit at 14 N m (the free motion peaks at 16.3, gravity alone needs
    11.7), torque becomes the active limit: its dense use stays ≤ 0.95 · 1.01 and exceeds
    0.9, and the motion is slower."""
    free = ready_motion(arm, REST, TARGET)
    tight = (dataclasses.replace(arm.limits[0], torque=(-14.0, 14.0)), arm.limits[1])
    motion = ready_motion(arm, REST, TARGET, limits=tight)
    assert 0.9 < motion.worst["torque"][0] <= 0.95 * 1.01
    assert motion.excess["torque"][0] < 0
    assert motion.duration > free.duration
    assert motion.trajectory.ok and motion.end_error < 1e-9


def test_through_waypoints(arm):
    """A spline path through a waypoint passes it and still respects every limit."""
    via = np.array([[1.0, 1.5]])
    motion = ready_motion(arm, REST, TARGET, waypoints=via)
    t = np.linspace(0.0, motion.duration, 4001)
    path = motion.trajectory.sample(t)[0].T
    assert np.min(np.linalg.norm(path - via[0], axis=1)) < 1e-3
    uses = np.concatenate([motion.worst[k] for k in ("velocity", "acceleration", "torque")])
    assert np.max(uses) <= 0.95 * 1.005
    assert motion.end_error < 1e-9


def test_bad_inputs_raise_input_error(arm):
    """Poses outside Φ, non-finite poses, coincident points and bad settings are named."""
    with pytest.raises(InputError, match=r"target\[1\] = 3.5 lies outside the joint range"):
        ready_motion(arm, REST, np.array([0.3, 3.5]))
    with pytest.raises(InputError, match="start = .* must be finite"):
        ready_motion(arm, np.array([np.nan, 0.0]), TARGET)
    with pytest.raises(InputError, match="coincident points"):
        ready_motion(arm, REST, REST)
    with pytest.raises(InputError, match=r"margin = 0.9 must lie in \[0.0, 0.5\]"):
        ReadySettings(margin=0.9)
    weak = (dataclasses.replace(arm.limits[0], torque=(-5.0, 5.0)), arm.limits[1])
    with pytest.raises(InputError, match="not feasible under the limits"):
        ready_motion(arm, REST, TARGET, limits=weak)


def test_timing_equals_toppras_constant_acceleration_parametrizer(arm):
    """The vectorized sampling reproduces toppra's ParametrizeConstAccel exactly (1e-12)."""
    from toppra.parametrizer import ParametrizeConstAccel

    motion = ready_motion(arm, REST, TARGET)
    traj = motion.trajectory
    ref = ParametrizeConstAccel(traj.path, traj.grid, traj.speed)
    t = np.linspace(0.0, motion.duration, 777)
    for order in range(3):
        assert np.max(np.abs(ref(t, order).T - traj.sample(t)[order])) < 1e-12
    assert abs(ref.duration - motion.duration) < 1e-12
