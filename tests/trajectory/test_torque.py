"""Torques along planned swings (wambat.trajectory.torque) against direct Pinocchio RNEA."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from wambat.errors import InputError
from wambat.trajectory.base import StartState, Terminal
from wambat.trajectory.mpc.generator import ArmMpc, MpcGenerator
from wambat.trajectory.quartic.generator import QuarticGenerator
from wambat.trajectory.torque import check_torque, joint_torques, rnea_linearization


@pytest.fixture(scope="module")
def swing(arm):
    """A two-joint MPC swing (batch axis = joints)."""
    plan = ArmMpc(arm, torque_limits=False).plan(
        np.array([[0.4, 0.0, 0.0], [0.8, 0.0, 0.0]]), np.array([[0.6, 1.0], [2.2, 4.0]]), 0.45)
    return plan.trajectory


def direct_rnea(arm, phi, omega, alpha):
    """pin.rnea on the reduced URDF model, one call per state, paper angles mapped by hand."""
    s, off = arm.derived.signs, arm.derived.offsets
    data = arm.model.createData()
    return np.array([s * pin.rnea(arm.model, data, s * (p - off), s * w, s * a)
                     for p, w, a in zip(phi, omega, alpha, strict=True)])


def test_check_agrees_with_direct_rnea_calls(arm, swing):
    """The torques of check_torque at its samples equal direct pin.rnea calls (1e-9 N m),
    with both the closed form and the Pinocchio path."""
    for method in ("closed_form", "rnea"):
        check = check_torque(arm, swing, step=5e-3, method=method)
        phi, omega, alpha = (np.moveaxis(v, 0, -1) for v in swing.sample(check.times))
        ref = direct_rnea(arm, phi, omega, alpha)
        assert np.max(np.abs(check.torques - ref)) < 1e-9
        assert check.ok
        assert np.allclose(check.peak, np.max(np.abs(ref), axis=0), atol=1e-9)


def test_worst_excess_and_its_time(arm, swing):
    """With J2's limit below the swing's peak, the check fails, and excess/time are the
    largest sampled |τ| − limit and where it occurs."""
    check = check_torque(arm, swing)
    tight = 0.9 * check.peak[1]
    limits = (arm.limits[0], dataclasses.replace(arm.limits[1], torque=(-tight, tight)))
    over = check_torque(arm, swing, limits=limits)
    assert not over.ok
    k = np.argmax(np.abs(over.torques[:, 1]))
    assert over.excess[1] == pytest.approx(abs(over.torques[k, 1]) - tight, abs=1e-12)
    assert over.time[1] == pytest.approx(over.times[k])
    assert over.excess[0] < 0      # J1 stays inside: negative = headroom
    assert over.times[-1] == pytest.approx(swing.duration)
    assert np.max(np.diff(over.times)) <= 5e-4 + 1e-15


def test_accepts_a_pair_of_one_joint_trajectories(arm):
    """Two one-joint trajectories (here quartics) give the same torques as their samples."""
    lim = arm.limits
    q = QuarticGenerator()
    trajs = [q.plan(StartState(0.5), Terminal(0.7, 0.5), 0.4, lim[0]),
             q.plan(StartState(1.0), Terminal(1.8, 2.0), 0.4, lim[1])]
    check = check_torque(arm, trajs, step=1e-2)
    phi = np.stack([t.sample(check.times)[0] for t in trajs], axis=-1)
    omega = np.stack([t.sample(check.times)[1] for t in trajs], axis=-1)
    alpha = np.stack([t.sample(check.times)[2] for t in trajs], axis=-1)
    assert np.max(np.abs(check.torques - direct_rnea(arm, phi, omega, alpha))) < 1e-9


def test_rnea_linearization_matches_finite_differences(arm):
    """τ and ∂τ/∂(φ, ω, α) from computeRNEADerivatives match central differences of the
    RNEA (1e-6) and the mass matrix (1e-12)."""
    rng = np.random.default_rng(42)
    phi = rng.uniform([-0.4, -0.9], [3.5, 3.1], (20, 2))
    omega = rng.uniform(-4, 4, (20, 2))
    alpha = rng.uniform(-50, 50, (20, 2))
    tau, d_phi, d_omega, d_alpha = rnea_linearization(arm, phi, omega, alpha)
    assert np.max(np.abs(tau - direct_rnea(arm, phi, omega, alpha))) < 1e-9
    eps = 1e-6
    for k in range(2):
        e = np.zeros(2)
        e[k] = eps
        for x, deriv, args in ((phi, d_phi, 0), (omega, d_omega, 1)):
            plus = [phi, omega, alpha]
            minus = [phi, omega, alpha]
            plus[args] = x + e
            minus[args] = x - e
            fd = (joint_torques(arm, *plus) - joint_torques(arm, *minus)) / (2 * eps)
            assert np.max(np.abs(fd - deriv[:, :, k])) < 1e-6
    assert np.max(np.abs(d_alpha - arm.mass_matrix(phi))) < 1e-12


def test_generator_trajectories_need_both_joints(arm):
    """A single one-joint trajectory batch of the wrong size is rejected by name."""
    traj = MpcGenerator().plan(StartState(1.0), Terminal(1.2, 0.0), 0.3, arm.limits[1])
    with pytest.raises(InputError, match="trajectory samples have 1 joints, expected 2"):
        check_torque(arm, _Wrap(traj))
    with pytest.raises(InputError, match="step = 0.0 must be > 0"):
        check_torque(arm, [traj, traj], step=0.0)
    with pytest.raises(InputError, match="method = 'aba' is unknown"):
        joint_torques(arm, np.zeros(2), np.zeros(2), np.zeros(2), method="aba")


class _Wrap:
    """A trajectory whose samples carry a joint axis of length 1."""

    def __init__(self, traj):
        self.traj = traj
        self.duration = traj.duration

    def sample(self, s):
        return tuple(np.asarray(v)[None] for v in self.traj.sample(s))
