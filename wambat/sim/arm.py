"""The simulated arm: the 2-DOF WAM's true dynamics and its 500 Hz joint tracking.

The planner believes the URDF's planar arm (`wambat.model.arm.Arm`). The simulated arm is
the same kinematics with a different truth (issue 14's noise model):

- the reduced Pinocchio model (joints wam_j2, wam_j4 = the paper's J1, J2) with each
  moving body's mass and rotational inertia scaled by (1 + u) (`ArmTruth`);
- the drives' reflected inertia as `model.armature` (Barrett's rotor inertias reflected
  through the transmissions: J1 0.128, J2 0.0346 kg m², docs/simulator.md), which
  Pinocchio's crba and aba add to the diagonal of M;
- the drives' viscous friction τ_f = -b ω, b = (1 + u) × the nominal b₀ (J1 0.78, J2 0.23
  N m s/rad), which the planner does not model.

Forward dynamics is Pinocchio's ABA: M(q) q̈ + h(q, q̇) = τ_q, with the paper's angles
φ = s q + offset (s = ±1 per joint), so q̇ = s ω and τ_q = s τ_φ. Joint tracking runs at
the control period (2 ms, libbarrett's 500 Hz): τ = τ_ff + K_p (φ_r − φ) + K_d (ω_r − ω)
with the feed-forward τ_ff = RNEA(φ_r, ω_r, α_r) + b₀ ω_r of the *controller's* model: the
URDF arm, the drives' nominal armature and nominal viscous friction b₀ (what a real WAM's
controller knows from Barrett's data; never the simulated arm's perturbed truth), at the
reference (at mid-tick when given),
saturated at the torque limits and held over the period; the state is integrated by RK4 in
`substeps` steps.

`SimulatedArm.step(reference) -> ArmState` is the whole API a backend needs; `mass_matrix`,
`state_within_tick` and `jump_within_tick` (or `apply_impulse`) serve the contact: the tick
that holds a strike is re-integrated to the contact time, ω jumps by Δω = −M⁻¹ Jᵀ I (56),
and the rest of the tick is integrated from there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from wambat.errors import InputError
from wambat.model.arm import Arm
from wambat.model.arm.drives import CONTROL_PERIOD, DRIVE_ARMATURE, DRIVE_VISCOUS_FRICTION
from wambat.model.impact import joint_velocity_jump
from wambat.validate import finite_array, positive, positive_int

__all__ = [
    "ArmState",
    "ArmTruth",
    "JointReference",
    "SimulatedArm",
    "TrackingGains",
]

TRACKING_BANDWIDTH = 40.0               # [rad/s] natural frequency of the PD loop
TRACKING_DAMPING = 1.0                  # damping ratio of the PD loop
_NOMINAL_INERTIA = (0.85, 0.17)         # [kg m²] diagonal of M with armature near the paper's pose


def _pair(name: str, value) -> np.ndarray:
    out = finite_array(name, value, shape=(2,))
    out = np.array(out, dtype=float)
    out.setflags(write=False)
    return out


@dataclass(frozen=True)
class ArmTruth:
    """How the simulated arm differs from the URDF: per moving body (J1's, J2's)."""

    mass_scale: tuple[float, float] = (1.0, 1.0)      # 1 + u of each body's mass
    inertia_scale: tuple[float, float] = (1.0, 1.0)   # 1 + u of each body's rotational inertia
    armature: tuple[float, float] = DRIVE_ARMATURE    # [kg m²]
    viscous_friction: tuple[float, float] = DRIVE_VISCOUS_FRICTION  # [N m s/rad] true b
    # [N m s/rad] the drives' nominal b₀, which the controller feeds forward (b = (1 + u) b₀)
    nominal_viscous_friction: tuple[float, float] = DRIVE_VISCOUS_FRICTION

    def __post_init__(self) -> None:
        for name in ("mass_scale", "inertia_scale"):
            v = _pair(name, getattr(self, name))
            if np.any(v <= 0.0):
                raise InputError(f"ArmTruth.{name} = {v.tolist()} must be > 0")
        for name in ("armature", "viscous_friction", "nominal_viscous_friction"):
            v = _pair(name, getattr(self, name))
            if np.any(v < 0.0):
                raise InputError(f"ArmTruth.{name} = {v.tolist()} must be >= 0")


@dataclass(frozen=True)
class TrackingGains:
    """PD gains of the joint tracking loop (per joint)."""

    stiffness: tuple[float, float] = tuple(  # type: ignore[assignment]
        m * TRACKING_BANDWIDTH**2 for m in _NOMINAL_INERTIA)                 # [N m/rad]
    damping: tuple[float, float] = tuple(  # type: ignore[assignment]
        2.0 * TRACKING_DAMPING * TRACKING_BANDWIDTH * m for m in _NOMINAL_INERTIA)  # [N m s/rad]

    def __post_init__(self) -> None:
        for name in ("stiffness", "damping"):
            if np.any(_pair(name, getattr(self, name)) < 0.0):
                raise InputError(f"TrackingGains.{name} = {getattr(self, name)!r} must be >= 0")


@dataclass(frozen=True)
class JointReference:
    """Reference of both joints at one control tick [rad, rad/s, rad/s²], each (2,)."""

    angle: np.ndarray
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(2))
    acceleration: np.ndarray = field(default_factory=lambda: np.zeros(2))

    def __post_init__(self) -> None:
        for name in ("angle", "velocity", "acceleration"):
            object.__setattr__(self, name, _pair(name, getattr(self, name)))


@dataclass(frozen=True)
class ArmState:
    """The simulated arm after a control tick."""

    t: float                  # [s]
    angle: np.ndarray         # (2,) φ [rad]
    velocity: np.ndarray      # (2,) ω [rad/s]
    torque: np.ndarray        # (2,) applied (saturated) torque over the last tick [N m]
    saturated: np.ndarray     # (2,) bool: the commanded torque hit a limit
    tracking_error: np.ndarray  # (2,) φ_r − φ at the start of the tick [rad]


class SimulatedArm:
    """The true arm under joint tracking. Not thread-safe (holds Pinocchio data)."""

    def __init__(self, arm: Arm, truth: ArmTruth | None = None, *,
                 gains: TrackingGains | None = None, control_period: float = CONTROL_PERIOD,
                 substeps: int = 2, feedforward_armature: tuple[float, float] = DRIVE_ARMATURE,
                 angle=(0.0, 1.6), velocity=(0.0, 0.0), t0: float = 0.0):
        self.arm = arm
        self.truth = truth or ArmTruth()
        self.gains = gains or TrackingGains()
        self.control_period = positive("control_period", control_period)
        self.substeps = positive_int("substeps", substeps)
        self._s = np.asarray(arm.derived.signs, dtype=float)
        self._off = np.asarray(arm.derived.offsets, dtype=float)
        self.model = self._true_model(arm.model, self.truth)
        self.data = self.model.createData()
        self._ff_model = arm.model.copy()
        self._ff_model.armature = np.array(_pair("feedforward_armature", feedforward_armature))
        self._ff_data = self._ff_model.createData()
        self._friction = np.asarray(self.truth.viscous_friction, dtype=float)
        self._ff_friction = np.asarray(self.truth.nominal_viscous_friction, dtype=float)
        self._kp = np.asarray(self.gains.stiffness, dtype=float)
        self._kd = np.asarray(self.gains.damping, dtype=float)
        self._tau_lo = np.array([j.torque[0] for j in arm.limits], dtype=float)
        self._tau_hi = np.array([j.torque[1] for j in arm.limits], dtype=float)
        self.reset(angle, velocity, t0)

    @staticmethod
    def _true_model(nominal: pin.Model, truth: ArmTruth) -> pin.Model:
        model = nominal.copy()
        for k, joint in enumerate(range(1, model.njoints)):  # the two moving bodies
            body = model.inertias[joint]
            model.inertias[joint] = pin.Inertia(body.mass * truth.mass_scale[k], body.lever,
                                                body.inertia * truth.inertia_scale[k])
        model.armature = np.array(truth.armature, dtype=float)
        return model

    # ------------------------------------------------------------------ state
    def reset(self, angle, velocity=(0.0, 0.0), t0: float = 0.0) -> ArmState:
        """Place the arm at rest (or moving) at time t0."""
        self.t = float(t0)
        self.angle = np.array(finite_array("angle", angle, shape=(2,)), dtype=float)
        self.velocity = np.array(finite_array("velocity", velocity, shape=(2,)), dtype=float)
        self.state = ArmState(self.t, self.angle.copy(), self.velocity.copy(), np.zeros(2),
                              np.zeros(2, bool), np.zeros(2))
        self._tick = (self.t, self.angle.copy(), self.velocity.copy(), np.zeros(2))
        return self.state

    def _q(self, phi: np.ndarray) -> np.ndarray:
        return self._s * (phi - self._off)

    def acceleration(self, phi: np.ndarray, omega: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """True joint accelerations α (2,) [rad/s²] under torques tau (2,) [N m] (ABA)."""
        tau_total = tau - self._friction * omega
        qdd = pin.aba(self.model, self.data, self._q(phi), self._s * omega, self._s * tau_total)
        return self._s * qdd

    def mass_matrix(self, phi=None) -> np.ndarray:
        """True M(φ) (2, 2) [kg m²] in the paper's angles, armature included (crba)."""
        phi = self.angle if phi is None else np.asarray(phi, dtype=float)
        M = pin.crba(self.model, self.data, self._q(phi))
        M = np.triu(M) + np.triu(M, 1).T
        return self._s[:, None] * M * self._s[None, :]

    def feedforward(self, reference: JointReference) -> np.ndarray:
        """τ_ff (2,) [N m]: the controller model's inverse dynamics at the reference, its
        armature included (Pinocchio's rnea adds armature × q̈ itself), plus the drives'
        nominal viscous torque b₀ ω_r."""
        tau_q = pin.rnea(self._ff_model, self._ff_data, self._q(reference.angle),
                         self._s * reference.velocity, self._s * reference.acceleration)
        return self._s * tau_q + self._ff_friction * reference.velocity

    # ------------------------------------------------------------------ stepping
    def step(self, reference: JointReference,
             ahead: JointReference | None = None) -> ArmState:
        """One control period: PD + feed-forward torque, saturated, held; RK4 integration.

        reference: the reference now (the PD's); ahead: the reference at mid-tick for the
        feed-forward (the torque is held over the tick, so the mid-tick inverse dynamics is
        its best constant; None: `reference`).
        """
        err = reference.angle - self.angle
        tau = (self.feedforward(reference if ahead is None else ahead) + self._kp * err
               + self._kd * (reference.velocity - self.velocity))
        saturated = (tau < self._tau_lo) | (tau > self._tau_hi)
        tau = np.clip(tau, self._tau_lo, self._tau_hi)
        self._tick = (self.t, self.angle.copy(), self.velocity.copy(), tau)
        phi, omega = self._integrate(self.angle, self.velocity, tau, self.control_period)
        self.t += self.control_period
        self.angle, self.velocity = phi, omega
        self.state = ArmState(self.t, phi.copy(), omega.copy(), tau, saturated, err)
        return self.state

    def _integrate(self, phi, omega, tau, duration: float):
        """RK4 over `duration` [s] with the torque held, in steps of at most a substep."""
        n = max(1, math.ceil(duration / (self.control_period / self.substeps) - 1e-9))
        h = duration / n
        for _ in range(n):
            k1p, k1w = omega, self.acceleration(phi, omega, tau)
            k2p = omega + 0.5 * h * k1w
            k2w = self.acceleration(phi + 0.5 * h * k1p, k2p, tau)
            k3p = omega + 0.5 * h * k2w
            k3w = self.acceleration(phi + 0.5 * h * k2p, k3p, tau)
            k4p = omega + h * k3w
            k4w = self.acceleration(phi + h * k3p, k4p, tau)
            phi = phi + h / 6.0 * (k1p + 2.0 * k2p + 2.0 * k3p + k4p)
            omega = omega + h / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w)
        return phi, omega

    def state_within_tick(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(φ, ω) at t inside the last tick, re-integrated from its start with its torque."""
        t0, phi0, omega0, tau = self._tick
        if not t0 <= t <= self.t + 1e-12:
            raise InputError(f"t = {t!r} lies outside the last tick [{t0}, {self.t}]")
        if t == t0:
            return phi0.copy(), omega0.copy()
        return self._integrate(phi0, omega0, tau, t - t0)

    def jump_within_tick(self, t: float, d_omega: np.ndarray) -> None:
        """Redo the last tick with ω jumping by d_omega (2,) at t (a strike, eq. (56))."""
        t0, _, _, tau = self._tick
        phi, omega = self.state_within_tick(t)
        omega = omega + np.asarray(d_omega, dtype=float)
        if self.t - t > 0.0:
            phi, omega = self._integrate(phi, omega, tau, self.t - t)
        self.angle, self.velocity = phi, omega
        self.state = ArmState(self.t, phi.copy(), omega.copy(), self.state.torque,
                              self.state.saturated, self.state.tracking_error)

    def apply_impulse(self, jacobian: np.ndarray, impulse: np.ndarray) -> np.ndarray:
        """Jump of ω at a strike, eq. (56): Δω = −M⁻¹ Jᵀ I; returns Δω (2,) [rad/s].

        jacobian: (2, 2) of the bat's contact point, u_b = J ω [m/rad]; impulse (2,) on the
        object [N s].
        """
        d_omega = joint_velocity_jump(jacobian, self.mass_matrix(), impulse)  # eq. (56)
        self.velocity = self.velocity + d_omega
        self.state = ArmState(self.t, self.angle.copy(), self.velocity.copy(),
                              self.state.torque, self.state.saturated, self.state.tracking_error)
        return d_omega
