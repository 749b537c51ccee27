"""`ArmTrajectory.sample` at one time on two quartics (the Python-float path the cycle takes
for the arm's state at t0 and t_a) equals its NumPy path bit for bit."""

from __future__ import annotations

import numpy as np

from wambat.planning.types import ArmState, ArmTrajectory
from wambat.trajectory import StartState, Terminal
from wambat.trajectory.quartic import QuarticGenerator, plan


def _numpy_sample(traj: ArmTrajectory, t: float):
    """The NumPy path (an array of one time), reshaped to a scalar time's (2,)."""
    return tuple(x.reshape(2) for x in traj.sample(np.array([t])))


def test_scalar_sample_equals_the_numpy_path(arm):
    rng = np.random.default_rng(11)
    for _ in range(300):
        tau = rng.uniform(0.05, 0.6)
        joints = tuple(plan(StartState(rng.uniform(-0.3, 1.0), rng.uniform(-1, 1),
                                       rng.uniform(-5, 5)),
                            Terminal(rng.uniform(-0.3, 2.0), rng.uniform(-4, 4)), tau,
                            arm.limits[k]) for k in range(2))
        t0 = rng.uniform(0.0, 1.0)
        traj = ArmTrajectory(t0, t0 + tau, joints, QuarticGenerator.name)
        for t in (t0 + rng.uniform(-0.1, tau + 0.1), t0, t0 + tau):
            fast = traj.sample(t)
            for a, b in zip(fast, _numpy_sample(traj, t), strict=True):
                assert a.shape == (2,) and np.array_equal(a, b)
        state = ArmState(t=t0, angle=np.zeros(2), running=traj)
        for a, b in zip(state.at(t0 + 0.5 * tau), _numpy_sample(traj, t0 + 0.5 * tau),
                        strict=True):
            assert np.array_equal(a, b)


def test_array_times_keep_the_numpy_path(arm):
    joints = tuple(plan(StartState(0.0, 0.0, 0.0), Terminal(0.3, 1.0), 0.3, arm.limits[k])
                   for k in range(2))
    traj = ArmTrajectory(0.0, 0.3, joints, "quartic")
    q, qd, qdd = traj.sample(np.linspace(-0.1, 0.4, 7))
    assert q.shape == qd.shape == qdd.shape == (7, 2)
    assert np.array_equal(q[0], traj.sample(0.0)[0]) and np.array_equal(q[-1], traj.sample(0.3)[0])
    assert np.isnan(traj.sample(np.nan)[0]).all()
