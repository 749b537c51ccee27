"""What the trajectory layer and the planner call on an arm: `ArmDynamics` and `ArmModel`.

`wambat.model.arm.Arm` implements both. Code that takes an arm types it with one of these
protocols, so a test double or another arm model (a different robot, a simulated plant with
perturbed parameters) can stand in, as long as it says honestly whether its inverse dynamics
is the planar closed form of its `planar` parameters (`closed_form_dynamics`): only then may
the MPC's compiled torque check (`wambat.trajectory.mpc.kernels.torque_check`, the closed
form of Section 5.2 on `planar`'s numbers) replace a call of `inverse_dynamics`.

Shapes: angles φ, velocities ω, accelerations α are (..., 2) [rad, rad/s, rad/s²] in the
paper's joint angles (Section 4.1); torques (..., 2) [N m] conjugate to φ.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

if TYPE_CHECKING:
    from wambat.config import JointLimits
    from wambat.model.arm.ik import IKSolutions
    from wambat.model.arm.planar import PlanarModel

__all__ = ["ArmDynamics", "ArmModel", "ReferenceDynamics"]


class ReferenceDynamics(Protocol):
    """An independent evaluation of the arm's dynamics (Pinocchio's RNEA on the URDF)."""

    def inverse_dynamics(self, phi: np.ndarray, omega: np.ndarray,
                         alpha: np.ndarray) -> np.ndarray:
        """Torques (..., 2) [N m] at states (..., 2)."""
        ...

    def rnea_derivatives(self, phi: np.ndarray, omega: np.ndarray, alpha: np.ndarray
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """τ (N, 2) [N m] and ∂τ/∂φ, ∂τ/∂ω, ∂τ/∂α (N, 2, 2) at N states (N, 2)."""
        ...


@runtime_checkable
class ArmDynamics(Protocol):
    """What the MPC (`wambat.trajectory.mpc.ArmMpc`), the torque check
    (`wambat.trajectory.torque`) and the ready motion (`wambat.trajectory.ready`) call."""

    @property
    def limits(self) -> tuple[JointLimits, JointLimits]:
        """The ranges (Φ, Ω, Ψ, jerk, torque) of J1 and J2."""
        ...

    @property
    def planar(self) -> PlanarModel:
        """The planar closed forms' parameters (lengths, angles, inertial parameters)."""
        ...

    @property
    def closed_form_dynamics(self) -> bool:
        """True when `inverse_dynamics(φ, ω, α)` is `planar.inverse_dynamics(self.planar, φ,
        ω, α)` (eq. (55)-(56) with gravity) exactly, so the closed form of `planar`'s numbers
        may be evaluated in its place (compiled)."""
        ...

    @property
    def reference(self) -> ReferenceDynamics:
        """The same dynamics from an independent evaluation (for the "rnea" torque method
        and the MPC's linearization of the torques)."""
        ...

    def inverse_dynamics(self, phi: np.ndarray, omega: np.ndarray,
                         alpha: np.ndarray) -> np.ndarray:
        """Joint torques (..., 2) [N m] at states (..., 2)."""
        ...


@runtime_checkable
class ArmModel(ArmDynamics, Protocol):
    """`ArmDynamics` and the bat's kinematics that the batting planner calls (Section 4)."""

    @property
    def face_offset(self) -> float:
        """Distance h/2 [m] of each bat face from the bat's centre line."""
        ...

    def normal(self, phi: np.ndarray, side: object) -> np.ndarray:
        """Contact normal n̂ (..., 2), pointing into the object. eq. (41)"""
        ...

    def contact_point(self, phi: np.ndarray, a: np.ndarray, side: object,
                      offset: float = 0.0) -> np.ndarray:
        """Point c (..., 2) [m] at offset a (...) [m] along t̂. eq. (42)"""
        ...

    def contact_velocity(self, phi: np.ndarray, omega: np.ndarray, a: np.ndarray,
                         side: object, offset: float = 0.0) -> np.ndarray:
        """Velocity u_b (..., 2) [m/s] of the bat point at offset a. eq. (52)"""
        ...

    def inverse_kinematics(self, c: np.ndarray, phi: np.ndarray, side: object = None,
                           offset: float = 0.0) -> IKSolutions:
        """Poses placing the bat at c (..., 2) with normal angle phi (...). eqs. (43)-(49)"""
        ...
