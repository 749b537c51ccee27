"""Helpers shared by the MPC tests (not a test module)."""

from __future__ import annotations

import numpy as np

from wambat.trajectory.dense_check import dense_check


class JointView:
    """One joint of a two-joint plan, for the one-joint validator."""

    def __init__(self, traj, joint):
        self.traj, self.joint, self.duration = traj, joint, traj.duration

    def sample(self, s):
        return tuple(v[self.joint] for v in self.traj.sample(s))

    def jerk(self, s):
        return self.traj.jerk(s)[self.joint]


def referee(traj, limits_k, joint=None):
    """The dense validator (20 kHz, refined extremes): worst violation per limit."""
    report = dense_check(traj if joint is None else JointView(traj, joint), limits_k)
    return {name: float(np.max(rep.violation)) for name, rep in report.limits.items()}
