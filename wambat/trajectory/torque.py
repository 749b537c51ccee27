"""Joint torques along a planned swing, checked against the WAM's torque limits.

The paper (Jia, Gardner, Mu, IJRR 2019, Sections 5.3 and 9) plans against kinematic ranges
only and names high-torque segments of the swing as a main source of tracking error. This
module evaluates the torques τ = M(φ) φ̈ + C(φ, φ̇) φ̇ + g(φ) of the planar arm with its bat
along any planned swing, densely sampled, and checks them against the torque ranges of
`wambat.config` (WAM continuous torques J2 ±84, J4 ±27 N m), so the planner can drop states
whose swing the arm cannot follow. Two evaluations give the same numbers:

- "closed_form": `wambat.model.arm.Arm.inverse_dynamics`, vectorized over all samples (default);
- "rnea": Pinocchio's RNEA on the reduced 2-DOF URDF model, one call per sample (reference).

`rnea_linearization` gives τ and its derivatives (`pin.computeRNEADerivatives`) at many
states, for the torque rows of the MPC (`wambat.trajectory.mpc`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from wambat.errors import InputError
from wambat.validate import choice, non_negative, positive

if TYPE_CHECKING:
    from wambat.config import JointLimits
    from wambat.model.arm.protocol import ArmDynamics
    from wambat.trajectory.base import Trajectory

__all__ = [
    "METHODS",
    "TorqueCheck",
    "check_torque",
    "joint_torques",
    "rnea_linearization",
    "sample_swing",
]

METHODS = ("closed_form", "rnea")
DEFAULT_STEP = 5e-4  # [s] sampling step of the check: 4 samples per 2 ms control period


@dataclass(frozen=True)
class TorqueCheck:
    """Torques along a swing against the limits (per joint: J1, J2).

    ok: every sample within the limits (to `tol`); excess: (2,) worst excess over the range
    [N m] (negative: the smallest headroom); time: (2,) when it happens [s from t_a];
    peak: (2,) largest |τ| [N m]; times: (m,) samples [s]; torques: (m, 2) [N m].
    """

    ok: bool
    excess: np.ndarray
    time: np.ndarray
    peak: np.ndarray
    times: np.ndarray
    torques: np.ndarray


def sample_swing(trajectory: Trajectory | Sequence[Trajectory], times: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(φ, ω, α) each (m, 2) of a two-joint swing at times (m,) [s from t_a].

    trajectory: a sequence of two one-joint trajectories (each with `.sample(s)`), or one
    trajectory whose `.sample(s)` returns arrays with a leading joint axis of length 2.
    """
    if isinstance(trajectory, Sequence):
        if len(trajectory) != 2:
            raise InputError(f"trajectory has {len(trajectory)} joints, expected 2")
        samples = [t.sample(times) for t in trajectory]
        parts = [np.stack(v, axis=-1) for v in zip(*samples, strict=True)]
    else:
        parts = [np.moveaxis(np.asarray(v), 0, -1) for v in trajectory.sample(times)]
        if parts[0].shape[-1] != 2:
            raise InputError(f"trajectory samples have {parts[0].shape[-1]} joints, expected 2")
    phi, omega, alpha = parts
    return phi, omega, alpha


def joint_torques(arm: ArmDynamics, phi: np.ndarray, omega: np.ndarray, alpha: np.ndarray,
                  method: str = "closed_form") -> np.ndarray:
    """Torques (..., 2) [N m] of the paper's joints at states (..., 2) [rad, rad/s, rad/s²]."""
    if choice("method", method, METHODS) == "closed_form":
        return arm.inverse_dynamics(phi, omega, alpha)
    return arm.reference.inverse_dynamics(phi, omega, alpha)


def check_torque(arm: ArmDynamics, trajectory: Trajectory | Sequence[Trajectory],
                 duration: float | None = None, step: float = DEFAULT_STEP,
                 limits: Sequence[JointLimits] | None = None,
                 method: str = "closed_form", tol: float = 0.0) -> TorqueCheck:
    """Sample the swing every `step` s (plus its end) and check the torques.

    arm: an `ArmDynamics` (`wambat.model.arm.Arm`); trajectory: see `sample_swing`;
    duration [s]: default the trajectory's `.duration` (the first joint's); limits: two
    `JointLimits` (default `arm.limits`), whose `.torque` ranges are used.
    """
    step = positive("step", step)
    tol = non_negative("tol", tol)
    if duration is None:
        first = trajectory[0] if isinstance(trajectory, Sequence) else trajectory
        duration = first.duration
    duration = positive("duration", duration)
    limits = arm.limits if limits is None else limits
    times = np.append(np.arange(0.0, duration, step), duration)
    phi, omega, alpha = sample_swing(trajectory, times)
    tau = joint_torques(arm, phi, omega, alpha, method)             # (m, 2)
    lo = np.array([lim.torque[0] for lim in limits])
    hi = np.array([lim.torque[1] for lim in limits])
    excess = np.maximum(tau - hi, lo - tau)                         # > 0 outside
    worst = np.argmax(excess, axis=0)
    ex = excess[worst, [0, 1]]
    with np.errstate(invalid="ignore"):
        ok = bool(np.all(ex <= tol))
    return TorqueCheck(ok, ex, times[worst], np.max(np.abs(tau), axis=0), times, tau)


def rnea_linearization(arm: ArmDynamics, phi: np.ndarray, omega: np.ndarray,
                       alpha: np.ndarray
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """τ (N, 2) [N m] and ∂τ/∂φ, ∂τ/∂ω, ∂τ/∂α (N, 2, 2) at N states (N, 2), from the arm's
    reference dynamics (`pin.computeRNEADerivatives` on the reduced model, one call per
    state: `wambat.model.arm.reference.PinocchioArm.rnea_derivatives`)."""
    return arm.reference.rnea_derivatives(phi, omega, alpha)
