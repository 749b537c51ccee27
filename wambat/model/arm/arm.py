"""The 2-DOF planar batting arm, derived from the 4-DOF WAM's Pinocchio model.

Section 4.1 and Fig. 7 of Jia, Gardner and Mu (IJRR 2019): the WAM's joints 1 and 3 are
locked (`pin.buildReducedModel`) so that joints 2 and 4, renamed J1 and J2, turn about
parallel axes normal to a vertical work plane Π. Everything planar is *measured from the
model*: the plane's embedding (Π's normal is the J1 axis, so positive joint motion is
counterclockwise; y is up against gravity), the link lengths l1, l2, the bat's rotation
φ_b, the angle offsets and signs between the paper's angles and the WAM's, and the two
bodies' inertial parameters. `Arm` evaluates the closed forms of `wambat.model.arm.planar`
with them; `Arm.reference` (`wambat.model.arm.reference`) computes the same quantities with
Pinocchio, for tests and benchmarks.

The paper's bat is a line; the physical bat is a board of thickness h whose faces lie
h/2 along ±n̂ from that line. The planar model keeps the paper's line (the bat's centre
line, so l2 and φ_b are the paper's for both faces); `face_offset` = h/2 is passed as
`offset` to move a point onto the face.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from wambat.config import ArmConfig, JointLimits
from wambat.config import load_arm as load_arm_config
from wambat.model.arm import planar as K
from wambat.model.arm.urdf import (
    BAT_FRAMES,
    PLANAR_JOINTS,
    Derived,
    derive,
    load_models,
)
from wambat.validate import finite, finite_array

if TYPE_CHECKING:
    from wambat.model.arm.ik import IKSolutions
    from wambat.model.arm.reference import PinocchioArm

__all__ = ["BAT_FRAMES", "PLANAR_JOINTS", "Arm", "load_arm"]


def _joint(name: str, value: object) -> np.ndarray:
    """`value` as a float array of real, finite numbers with a last axis of 2 (J1, J2)."""
    return finite_array(name, value, shape=(2,))


def load_arm(config: ArmConfig | None = None) -> Arm:
    """Build the planar arm from `config` (default: `wambat.config.load_arm()`).

    Raises ConfigError naming the file and key when the URDF is missing or unreadable,
    the locked joints do not give a vertical plane of motion, or the URDF's bat does not
    match `config.bat`.
    """
    config = config if config is not None else load_arm_config()
    full, reduced = load_models(config)
    return Arm(config, full, reduced, derive(config, full, reduced))


@dataclass(frozen=True, repr=False, eq=False)
class Arm:
    """The planar arm of Fig. 6 made of the WAM; all methods vectorized over batch axes.

    Angles `phi` (..., 2) [rad] and velocities `omega` (..., 2) [rad/s] are the paper's;
    `side` is +1 (front face) or -1 (back face), scalar or broadcastable to the batch.
    """

    config: ArmConfig
    full_model: pin.Model = field(compare=False)
    model: pin.Model = field(compare=False)  # reduced: the joints (wam_j2, wam_j4) = (J1, J2)
    derived: Derived = field(compare=False)

    def __repr__(self) -> str:
        return (f"Arm(urdf={str(self.config.urdf)!r}, configuration={self.config.configuration!r}, "
                f"l1={self.l1:.6f}, l2={self.l2:.6f}, phi_b={self.phi_b:.6f}, l_b={self.l_b:.6f})")

    # ------------------------------------------------------------------ figures
    @property
    def planar(self) -> K.PlanarModel:
        """The closed-form parameters (lengths, angles, inertial parameters)."""
        return self.derived.planar

    @property
    def l1(self) -> float:
        return self.derived.planar.l1

    @property
    def l2(self) -> float:
        return self.derived.planar.l2

    @property
    def phi_b(self) -> float:
        return self.derived.planar.phi_b

    @property
    def l_b(self) -> float:
        return self.derived.planar.l_b

    @property
    def face_offset(self) -> float:
        """Distance h/2 [m] of each bat face from the bat's centre line."""
        return self.derived.face_offset

    @property
    def limits(self) -> tuple[JointLimits, JointLimits]:
        """The paper's ranges (Φ, Ω, Ψ, jerk, torque) of J1, J2 from the configuration."""
        return self.config.joints

    @property
    def data(self) -> pin.Data:
        """A fresh Pinocchio data for `model` (each call returns a new one)."""
        return self.model.createData()

    @property
    def frame_ids(self) -> dict[str, int]:
        """Reduced-model frame ids of the bat frames: mount, tip, and the paper's front and back.

        "front"/"back" are the paper's sides (Section 4.1); a mirroring lock maps them to the
        URDF's bat_back/bat_front (see `frame_names`).
        """
        return {key: self.model.getFrameId(name) for key, name in self.frame_names.items()}

    @property
    def frame_names(self) -> dict[str, str]:
        """URDF frame names of the bat's mount, tip, and the paper's front and back faces."""
        return {"mount": BAT_FRAMES["mount"], "tip": BAT_FRAMES["tip"], **self.derived.face_frames}

    @cached_property
    def reference(self) -> PinocchioArm:
        """The same quantities computed with Pinocchio (`reference.PinocchioArm`)."""
        from wambat.model.arm.reference import PinocchioArm

        return PinocchioArm(self)

    @property
    def closed_form_dynamics(self) -> bool:
        """Whether `inverse_dynamics` is the closed form of `planar` (eq. (55)-(56) with
        gravity): True for `Arm`, False for a subclass that overrides it (`ArmDynamics`)."""
        return type(self).inverse_dynamics is Arm.inverse_dynamics

    def geometry_models(self) -> tuple[pin.GeometryModel, pin.GeometryModel]:
        """(visual, collision) geometry of the URDF's primitives, attached to `model`'s joints."""
        path = str(self.config.urdf)
        geoms = [pin.buildGeomFromUrdf(self.full_model, path, kind)
                 for kind in (pin.GeometryType.VISUAL, pin.GeometryType.COLLISION)]
        locked = sorted(self.full_model.getJointId(n) for n in self.config.locked)
        _, reduced_geoms = pin.buildReducedModel(self.full_model, geoms, locked,
                                                 np.array(self.derived.q_locked))
        return reduced_geoms[0], reduced_geoms[1]

    # ------------------------------------------------------------------ angles
    def planar_from_wam(self, q: np.ndarray) -> np.ndarray:
        """Paper angles φ (..., 2) from the reduced model's joint angles q = (θ2, θ4) (..., 2)."""
        q = finite_array("q", q, shape=(2,))
        return self.derived.signs * q + self.derived.offsets

    def wam_from_planar(self, phi: np.ndarray) -> np.ndarray:
        """Reduced-model joint angles q = (θ2, θ4) (..., 2) from the paper's φ (..., 2)."""
        phi = finite_array("phi", phi, shape=(2,))
        return self.derived.signs * (phi - self.derived.offsets)

    def full_configuration(self, phi: np.ndarray) -> np.ndarray:
        """Full 4-DOF WAM configuration (..., 4) [rad] for the paper's φ (..., 2)."""
        q = self.wam_from_planar(phi)
        out = np.broadcast_to(self.derived.q_locked, q.shape[:-1] + (self.full_model.nq,)).copy()
        out[..., list(self.derived.planar_q_index)] = q
        return out

    def wam_ranges(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """The URDF's joint ranges of wam_j2, wam_j4 expressed as ranges of φ1, φ2 [rad]."""
        return self.derived.wam_ranges

    # ------------------------------------------------------------------ kinematics
    # The methods check their input (real, finite, trailing shape (2,) for φ, ω, α, τ, c)
    # and evaluate `wambat.model.arm.planar`, whose functions do not.
    def normal(self, phi: np.ndarray, side: object) -> np.ndarray:
        """Contact normal n̂ (..., 2), pointing into the object. eq. (41)"""
        return K.normal(self.planar, _joint("phi", phi), side)

    def tangent(self, phi: np.ndarray, side: object) -> np.ndarray:
        """Contact tangent t̂ (..., 2). eq. (41)-(42)"""
        return K.tangent(self.planar, _joint("phi", phi), side)

    def link2_end(self, phi: np.ndarray) -> np.ndarray:
        """End of link 2 = the bat's mount (..., 2) [m]."""
        return K.link2_end(self.planar, _joint("phi", phi))

    def contact_point(self, phi: np.ndarray, a: np.ndarray, side: object,
                      offset: float = 0.0) -> np.ndarray:
        """Point c (..., 2) [m] at offset a (...) [m] along t̂ from the end of link 2. eq. (42)"""
        return K.contact_point(self.planar, _joint("phi", phi), finite_array("a", a), side,
                               finite("offset", offset))

    def contact_velocity(self, phi: np.ndarray, omega: np.ndarray, a: np.ndarray, side: object,
                         offset: float = 0.0) -> np.ndarray:
        """Velocity u_b (..., 2) [m/s] of the bat point at offset a. eq. (52)"""
        return K.contact_velocity(self.planar, _joint("phi", phi), _joint("omega", omega),
                                  finite_array("a", a), side, finite("offset", offset))

    def contact_jacobian(self, phi: np.ndarray, a: np.ndarray, side: object,
                         offset: float = 0.0) -> np.ndarray:
        """∂c/∂φ (..., 2, 2) with a fixed: u_b = J ω."""
        return K.contact_jacobian(self.planar, _joint("phi", phi), finite_array("a", a), side,
                                  finite("offset", offset))

    def contact_offset(self, phi: np.ndarray, c: np.ndarray, side: object) -> np.ndarray:
        """Signed offset a (...) [m] of the point c (..., 2) along t̂."""
        return K.contact_offset(self.planar, _joint("phi", phi), _joint("c", c), side)

    def on_bat(self, a: np.ndarray, side: object) -> np.ndarray:
        """Mask (...): offset a lies on the bat. eq. (44)"""
        return K.on_bat(self.planar, finite_array("a", a), side)

    def inverse_kinematics(self, c: np.ndarray, phi: np.ndarray, side: object = None,
                           offset: float = 0.0) -> IKSolutions:
        """Closed-form IK (45)-(48) with (44), (49) flags; see `wambat.model.arm.ik.solve`."""
        from wambat.model.arm.ik import solve

        ranges = (self.limits[0].angle, self.limits[1].angle)
        return solve(self.planar, c, phi, side=side, ranges=ranges, offset=offset)

    # ------------------------------------------------------------------ dynamics
    def mass_matrix(self, phi: np.ndarray) -> np.ndarray:
        """M(φ) (..., 2, 2) [kg m²], arm with bat."""
        return K.mass_matrix(self.planar, _joint("phi", phi))

    def coriolis(self, phi: np.ndarray, omega: np.ndarray) -> np.ndarray:
        """C(φ, ω) ω (..., 2) [N m]."""
        return K.coriolis(self.planar, _joint("phi", phi), _joint("omega", omega))

    def gravity_torque(self, phi: np.ndarray) -> np.ndarray:
        """Gravity torques (..., 2) [N m]."""
        return K.gravity_torque(self.planar, _joint("phi", phi))

    def inverse_dynamics(self, phi: np.ndarray, omega: np.ndarray, alpha: np.ndarray) -> np.ndarray:
        """Joint torques (..., 2) [N m] conjugate to φ (WAM torques: `signs` * τ)."""
        return K.inverse_dynamics(self.planar, _joint("phi", phi), _joint("omega", omega),
                                  _joint("alpha", alpha))

    def forward_dynamics(self, phi: np.ndarray, omega: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Joint accelerations (..., 2) [rad/s²] under torques tau (..., 2) [N m]."""
        return K.forward_dynamics(self.planar, _joint("phi", phi), _joint("omega", omega),
                                  _joint("tau", tau))

    # ------------------------------------------------------------------ report
    def summary(self) -> dict:
        """The derived planar model as a JSON-able dict (for `wambat info`)."""
        d, p = self.derived, self.planar
        return {
            "urdf": str(self.config.urdf),
            "configuration": self.config.configuration,
            "locked": dict(self.config.locked),
            "l1": p.l1, "l2": p.l2, "phi_b": p.phi_b, "l_b": p.l_b,
            "face_offset": d.face_offset,
            "angle_map": {"rule": "phi_i = sign_i * q_i + offset_i", "joints": list(PLANAR_JOINTS),
                          "signs": d.signs.tolist(), "offsets": d.offsets.tolist()},
            "plane": {"origin_world": d.origin.tolist(), "x_world": d.x_axis.tolist(),
                      "y_world": d.y_axis.tolist(), "normal_world": d.normal_axis.tolist()},
            "wam_ranges_as_phi": [list(r) for r in d.wam_ranges],
            "config_ranges_phi": [list(j.angle) for j in self.limits],
            "bodies": {"m1": p.m1, "r1": p.r1, "beta1": p.beta1, "inertia1": p.inertia1,
                       "m2": p.m2, "r2": p.r2, "beta2": p.beta2, "inertia2": p.inertia2},
            "total_moving_mass": p.m1 + p.m2,
            "paper": {"l1": self.config.paper.l1, "l2": self.config.paper.l2,
                      "phi_b": self.config.paper.phi_b, "l_b": self.config.paper.l_b},
            "notes": list(d.notes),
        }

