"""The planar arm's quantities computed with Pinocchio: the reference for the closed forms.

Same signatures as `wambat.model.arm.Arm` (paper angles, `side` = +1 front / -1 back), but every
value comes from Pinocchio's algorithms on the reduced model (frame placements and
Jacobians, crba, rnea, aba, generalized gravity), mapped into Π with the derived embedding
and angle map (φ = sign · q + offset, so q̇ = sign · ω and τ_φ = sign · τ_q). Batches are
looped over in Python: use it for tests and benchmarks, not in planning loops.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
import pinocchio as pin

from wambat.model.arm.planar import check_side
from wambat.model.arm.urdf import Derived
from wambat.validate import finite_array


class _ArmParts(Protocol):
    """What `PinocchioArm` reads of a `wambat.model.arm.Arm` (which imports this module)."""

    @property
    def model(self) -> pin.Model: ...       # the reduced model: joints (J1, J2)

    @property
    def derived(self) -> Derived: ...

    @property
    def frame_ids(self) -> dict[str, int]: ...

__all__ = ["PinocchioArm"]


def _batch(*arrays: np.ndarray, tails: tuple[int, ...]) -> tuple[tuple[int, ...], list[np.ndarray]]:
    """Broadcast arrays over their batch axes (trailing dims `tails`) and flatten the batch."""
    shapes = [np.shape(a)[: np.ndim(a) - t] for a, t in zip(arrays, tails, strict=True)]
    batch = np.broadcast_shapes(*shapes)
    flat = []
    for a, t in zip(arrays, tails, strict=True):
        a = np.asarray(a, dtype=float)
        tail = a.shape[a.ndim - t:] if t else ()
        flat.append(np.broadcast_to(a, batch + tail).reshape((-1,) + tail))
    return batch, flat


class PinocchioArm:
    """Pinocchio evaluation of the planar arm `arm` (a `wambat.model.arm.Arm`)."""

    def __init__(self, arm: _ArmParts) -> None:
        self.arm = arm
        self.model = arm.model
        self.data = arm.model.createData()
        d = arm.derived
        self._d = d
        self._S = np.diag(d.signs)
        self._P = np.stack([d.x_axis, d.y_axis])  # (2, 3) world -> Π
        ids = arm.frame_ids
        self._mount = ids["mount"]
        # the front normal and the face offset, in the mount frame (from the URDF frames)
        pin.framesForwardKinematics(self.model, self.data, pin.neutral(self.model))
        mount = self.data.oMf[ids["mount"]]
        front = self.data.oMf[ids["front"]]
        self._n_front_local = mount.rotation.T @ front.rotation[:, 2]

    def _q(self, phi: np.ndarray) -> np.ndarray:
        return self._d.signs * (np.asarray(phi, dtype=float) - self._d.offsets)

    def _point_local(self, a: float, side: int, offset: float) -> np.ndarray:
        # c = end + a t̂ with t̂ = -side · (bat axis) -> a distance -side·a along the axis (z).
        return np.array([0.0, 0.0, -side * a]) + offset * side * self._n_front_local

    def frame_position(self, phi: np.ndarray, frame: str) -> np.ndarray:
        """Planar position (..., 2) [m] of a named frame of the reduced model."""
        fid = self.model.getFrameId(frame)
        batch, (phi_f,) = _batch(phi, tails=(1,))
        out = np.empty((len(phi_f), 2))
        for i, p in enumerate(phi_f):
            pin.framesForwardKinematics(self.model, self.data, self._q(p))
            out[i] = self._d.to_planar(self.data.oMf[fid].translation)
        return out.reshape(batch + (2,))

    def contact_point(self, phi: np.ndarray, a: np.ndarray, side: object,
                      offset: float = 0.0) -> np.ndarray:
        """Planar point (..., 2) [m]: the bat point at offset a, placed by Pinocchio."""
        batch, (phi_f, a_f, s_f) = _batch(phi, a, check_side(side), tails=(1, 0, 0))
        out = np.empty((len(phi_f), 2))
        for i in range(len(phi_f)):
            pin.framesForwardKinematics(self.model, self.data, self._q(phi_f[i]))
            p = self.data.oMf[self._mount].act(self._point_local(a_f[i], int(s_f[i]), offset))
            out[i] = self._d.to_planar(p)
        return out.reshape(batch + (2,))

    def contact_jacobian(self, phi: np.ndarray, a: np.ndarray, side: object,
                         offset: float = 0.0) -> np.ndarray:
        """∂c/∂φ (..., 2, 2) from Pinocchio's frame Jacobian at the mount."""
        batch, (phi_f, a_f, s_f) = _batch(phi, a, check_side(side), tails=(1, 0, 0))
        out = np.empty((len(phi_f), 2, 2))
        for i in range(len(phi_f)):
            q = self._q(phi_f[i])
            J = pin.computeFrameJacobian(self.model, self.data, q, self._mount,
                                         pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            M = self.data.oMf[self._mount]
            r = M.rotation @ self._point_local(a_f[i], int(s_f[i]), offset)  # mount -> point
            Jp = J[:3] - pin.skew(r) @ J[3:]  # v_p = v + ω × r
            out[i] = self._P @ Jp @ self._S
        return out.reshape(batch + (2, 2))

    def contact_velocity(self, phi: np.ndarray, omega: np.ndarray, a: np.ndarray, side: object,
                         offset: float = 0.0) -> np.ndarray:
        """Velocity (..., 2) [m/s] of the bat point from Pinocchio's frame velocity."""
        batch, (phi_f, w_f, a_f, s_f) = _batch(phi, omega, a, check_side(side), tails=(1, 1, 0, 0))
        out = np.empty((len(phi_f), 2))
        for i in range(len(phi_f)):
            q, v = self._q(phi_f[i]), self._d.signs * w_f[i]
            pin.forwardKinematics(self.model, self.data, q, v)
            pin.updateFramePlacements(self.model, self.data)
            vel = pin.getFrameVelocity(self.model, self.data, self._mount,
                                       pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            r = self.data.oMf[self._mount].rotation @ self._point_local(a_f[i], int(s_f[i]), offset)
            out[i] = self._P @ (vel.linear + np.cross(vel.angular, r))
        return out.reshape(batch + (2,))

    def mass_matrix(self, phi: np.ndarray) -> np.ndarray:
        """M(φ) (..., 2, 2) from crba."""
        batch, (phi_f,) = _batch(phi, tails=(1,))
        out = np.empty((len(phi_f), 2, 2))
        for i, p in enumerate(phi_f):
            M = pin.crba(self.model, self.data, self._q(p))
            M = np.triu(M) + np.triu(M, 1).T
            out[i] = self._S @ M @ self._S
        return out.reshape(batch + (2, 2))

    def inverse_dynamics(self, phi: np.ndarray, omega: np.ndarray,
                         alpha: np.ndarray) -> np.ndarray:
        """Joint torques (..., 2) [N m] conjugate to φ, from rnea."""
        batch, (p_f, w_f, a_f) = _batch(phi, omega, alpha, tails=(1, 1, 1))
        s = self._d.signs
        out = np.empty((len(p_f), 2))
        for i in range(len(p_f)):
            out[i] = s * pin.rnea(self.model, self.data, self._q(p_f[i]), s * w_f[i], s * a_f[i])
        return out.reshape(batch + (2,))

    def rnea_derivatives(self, phi: np.ndarray, omega: np.ndarray, alpha: np.ndarray
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """τ (N, 2) [N m] and ∂τ/∂φ, ∂τ/∂ω, ∂τ/∂α (N, 2, 2) at N states (N, 2).

        `pin.computeRNEADerivatives` once per state; the paper's angles map as
        q = S (φ − offset), so τ_φ = S τ_q and ∂τ_φ/∂φ = S ∂τ_q/∂q S.
        """
        phi = finite_array("phi", phi, shape=(None, 2), exact=True)
        omega = finite_array("omega", omega, shape=(None, 2), exact=True)
        alpha = finite_array("alpha", alpha, shape=(None, 2), exact=True)
        signs, offsets = self._d.signs, self._d.offsets
        data = self.model.createData()
        n = len(phi)
        tau = np.empty((n, 2))
        d_q, d_v, d_a = (np.empty((n, 2, 2)) for _ in range(3))
        outer = np.outer(signs, signs)
        for i in range(n):
            q = signs * (phi[i] - offsets)
            dq, dv, da = pin.computeRNEADerivatives(self.model, data, q, signs * omega[i],
                                                    signs * alpha[i])
            da = np.triu(da) + np.triu(da, 1).T      # Pinocchio fills the upper triangle of M
            tau[i] = signs * data.tau
            d_q[i], d_v[i], d_a[i] = outer * dq, outer * dv, outer * da
        return tau, d_q, d_v, d_a

    def gravity_torque(self, phi: np.ndarray) -> np.ndarray:
        """Gravity torques (..., 2) [N m] from computeGeneralizedGravity."""
        batch, (p_f,) = _batch(phi, tails=(1,))
        s = self._d.signs
        out = np.array([s * pin.computeGeneralizedGravity(self.model, self.data, self._q(p))
                        for p in p_f]).reshape(-1, 2)
        return out.reshape(batch + (2,))

    def forward_dynamics(self, phi: np.ndarray, omega: np.ndarray,
                         tau: np.ndarray) -> np.ndarray:
        """Joint accelerations (..., 2) [rad/s²] from aba."""
        batch, (p_f, w_f, t_f) = _batch(phi, omega, tau, tails=(1, 1, 1))
        s = self._d.signs
        out = np.empty((len(p_f), 2))
        for i in range(len(p_f)):
            out[i] = s * pin.aba(self.model, self.data, self._q(p_f[i]), s * w_f[i], s * t_f[i])
        return out.reshape(batch + (2,))
