"""The arm protocols: `Arm` implements them, and the trajectory layer honours
`closed_form_dynamics` (a stand-in arm with other dynamics is not replaced by the compiled
closed form)."""

from __future__ import annotations

import numpy as np

from wambat.model.arm import Arm, ArmDynamics, ArmModel
from wambat.trajectory.mpc import ArmMpc, MpcStatus
from wambat.trajectory.torque import check_torque

OFFSET = np.array([5.0, -2.0])   # [N m] the stand-in's torques differ from the closed form


class _ShiftedArm:
    """An `ArmDynamics` whose torques are the arm's plus a constant (a perturbed plant)."""

    def __init__(self, arm: Arm):
        self._arm = arm
        self.limits = arm.limits
        self.planar = arm.planar
        self.reference = arm.reference
        self.closed_form_dynamics = False

    def inverse_dynamics(self, phi, omega, alpha):
        return self._arm.inverse_dynamics(phi, omega, alpha) + OFFSET


def test_arm_implements_both_protocols(arm):
    assert isinstance(arm, ArmDynamics) and isinstance(arm, ArmModel)
    assert arm.closed_form_dynamics is True
    assert isinstance(_ShiftedArm(arm), ArmDynamics)
    assert not isinstance(_ShiftedArm(arm), ArmModel)     # no bat kinematics


def test_subclass_overriding_dynamics_is_not_closed_form(arm):
    class Heavier(Arm):
        def inverse_dynamics(self, phi, omega, alpha):
            return 2.0 * super().inverse_dynamics(phi, omega, alpha)

    heavier = Heavier(arm.config, arm.full_model, arm.model, arm.derived)
    assert heavier.closed_form_dynamics is False


def test_mpc_torque_check_calls_a_stand_in_arms_dynamics(arm):
    """The MPC's exact torque check of a stand-in arm equals `check_torque` with that arm
    (its own dynamics, offset by OFFSET from the closed form), not the compiled closed form."""
    start = np.array([[0.4, 0.0, 0.0], [0.8, 0.0, 0.0]])
    terminal = np.array([[0.6, 1.0], [2.2, 4.0]])
    own = ArmMpc(arm, torque_limits=False).plan(start, terminal, 0.45)
    shifted = ArmMpc(_ShiftedArm(arm), torque_limits=False).plan(start, terminal, 0.45)
    assert own.status is MpcStatus.SOLVED and shifted.status is MpcStatus.SOLVED
    direct = check_torque(_ShiftedArm(arm), shifted.trajectory, 0.45)
    assert np.allclose(shifted.torque.torques, direct.torques, atol=1e-9)
    assert np.allclose(shifted.torque.torques - own.torque.torques, OFFSET, atol=1e-6)
