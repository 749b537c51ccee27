"""The typed values that travel between the planner's steps and out of a planning cycle.

- `ObjectState`: the object's estimated state at a time (the planner's input, Algorithm 1
  line 5), built from a `wambat.estimation.Estimate` or given directly (the CLI).
- `ArmState`: the arm's joint angles, velocities and accelerations at t0, with the running
  trajectories (if any) from which the state at the switch time t_a is taken.
- `PredictedObject`: the object's predicted pose and motion at a batting time t*
  (Algorithm 1 lines 9-10).
- `ArmTrajectory`: the two new joint trajectories (59) on [t_a, t*], switching in at t_a.
- `Plan` / `NoPlan`: a cycle's outcome. `NoPlan.reason` is a `Reason`; nothing in a cycle
  raises on a bad estimate.

Angles in rad, positions in m, velocities in SI units, in the paper's world frame (joint 1
at the origin, x to the right, y up).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from wambat.trajectory.base import Trajectory
from wambat.trajectory.quartic import QuarticTrajectory

__all__ = ["ArmState", "ArmTrajectory", "NoPlan", "ObjectState", "Plan", "PredictedObject",
           "Reason"]


class Reason(enum.Enum):
    """Why a cycle returned no plan: the unusable input, or the constraint that emptied Ξ."""

    NON_FINITE_ESTIMATE = "the estimate has a non-finite position, velocity, angle or spin"
    IMPLAUSIBLE_ESTIMATE = ("the estimate's speed, spin, spin decay or online coefficients are "
                            "beyond any thrown object's")
    NOT_CONVERGED = "the estimate has not converged (Algorithm 1 line 6)"
    BAD_ARM_STATE = "the arm state is non-finite or outside the joint ranges"
    T_STAR_PAST = "the batting time lies before the switch time t_a plus the minimum swing"
    OUT_OF_REACH = "the object is beyond the arm's reach at every batting time tried"
    NO_POSE = "no feasible pose: (44) or (49) fails for every contact point"
    NO_OMEGA2 = "joint 2's reachable velocities (58), (61)-(64) are empty for every pose"
    NO_OMEGA1 = "joint 1's reachable velocities with the impact condition (55) are empty"
    NO_TASK = "no state satisfies the task constraint (53): the target is never bracketed"
    NO_TRAJECTORY = "the chosen state's trajectory failed the generator's check"
    NO_STOP = "the arm cannot stop after the chosen state within its limits and joint stops"
    SECOND_CONTACT = ("the bat touches the object again after the strike (the planner's own "
                      "model) for every state tried")


@dataclass(frozen=True)
class ObjectState:
    """The object's estimated state at time t (Section 3.2).

    position, velocity: (2,) [m, m/s]; theta [rad], omega [rad/s]: rotation and spin in the
    work plane; converged: Algorithm 1 line 6; covariance: (4, 4) of (p, v) or None;
    decay_rate: λ [1/s] of ω̇_o = −λ ω_o (0: the paper's constant spin; see
    `wambat.model.flight.spin_decay`); e_d [1/m], e_m [-]: eq. (35)'s coefficients estimated
    online (Section 9.1) when the estimate carries them, NaN when it does not (the planner then
    predicts with the configured object's Table 2 values).
    """

    t: float
    position: np.ndarray
    velocity: np.ndarray
    theta: float = 0.0
    omega: float = 0.0
    converged: bool = True
    covariance: np.ndarray | None = None
    decay_rate: float = 0.0
    omega_sigma: float = math.nan   # [rad/s] σ of omega (NaN: not given)
    e_d: float = math.nan           # [1/m] online drag constant (NaN: Table 2's)
    e_m: float = math.nan           # [-] online lift constant (NaN: Table 2's)

    @classmethod
    def from_estimate(cls, estimate: Any) -> ObjectState:
        """From a `wambat.estimation.Estimate` (its NaN angle and spin are kept as NaN; its
        e_d, e_m only when it estimated them, i.e. its `coefficient_sigma` is finite)."""
        sigma = getattr(estimate, "coefficient_sigma", (math.nan, math.nan))
        online = all(math.isfinite(float(x)) for x in sigma)
        return cls(t=float(estimate.t), position=np.array(estimate.position, dtype=float),
                   velocity=np.array(estimate.velocity, dtype=float),
                   theta=float(getattr(estimate, "theta", 0.0)),
                   omega=float(getattr(estimate, "omega", 0.0)),
                   converged=bool(getattr(estimate, "converged", True)),
                   covariance=getattr(estimate, "covariance", None),
                   decay_rate=float(getattr(estimate, "decay_rate", 0.0)),
                   omega_sigma=float(getattr(estimate, "omega_sigma", math.nan)),
                   e_d=float(estimate.e_d) if online else math.nan,
                   e_m=float(estimate.e_m) if online else math.nan)

    def without_rotation(self) -> ObjectState:
        """The same state with a NaN angle, spin or decay read as 0 (a ball's rotation is
        untracked)."""
        theta = self.theta if math.isfinite(self.theta) else 0.0
        omega = self.omega if math.isfinite(self.omega) else 0.0
        decay = self.decay_rate if math.isfinite(self.decay_rate) else 0.0
        return replace(self, theta=theta, omega=omega, decay_rate=decay)

    def is_finite(self) -> bool:
        p, v = np.asarray(self.position, float), np.asarray(self.velocity, float)
        return (p.shape == (2,) and v.shape == (2,) and bool(np.all(np.isfinite(p)))
                and bool(np.all(np.isfinite(v))) and math.isfinite(self.t)
                and math.isfinite(self.theta) and math.isfinite(self.omega)
                and math.isfinite(self.decay_rate))


@dataclass(frozen=True)
class PredictedObject:
    """The object at the batting time t*: centre (2,) [m], velocity (2,) [m/s], θ_o, ω_o;
    uncertainty: the covariance (3, 3) of (v_x, v_y, ω_o) at t* the estimate gives, or None
    (region mode's robust choice reads it, `planning/robust.py`)."""

    t: float
    position: np.ndarray
    velocity: np.ndarray
    theta: float
    omega: float
    uncertainty: np.ndarray | None = None


@dataclass(frozen=True)
class ArmTrajectory:
    """Both joints' trajectories on [t_start, t_end]: joint k is `joints[k]` in s = t − t_start."""

    t_start: float            # t_a [s]
    t_end: float              # t* [s]
    joints: tuple[Trajectory, Trajectory]
    generator: str

    def sample(self, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(angle, velocity, acceleration), each t.shape + (2,), at absolute times t [s].

        Times are clipped to [t_start, t_end]. One finite time on two quartics (59) in
        Python floats (`_quartics_at`: the same operations, a tenth of the NumPy calls)."""
        if np.ndim(t) == 0 and math.isfinite(t) and all(
                type(j) is QuarticTrajectory and j.coefficients.shape == (5,)
                for j in self.joints):
            return _quartics_at(self.joints, min(max(float(t), self.t_start), self.t_end)
                                - self.t_start)
        t = np.asarray(t, dtype=float)
        s = np.clip(t, self.t_start, self.t_end) - self.t_start
        out = [j.sample(np.atleast_1d(s)) for j in self.joints]
        return tuple(np.stack([np.asarray(o[i]).reshape(np.atleast_1d(s).shape)
                               for o in out], axis=-1).reshape(t.shape + (2,))
                     for i in range(3))  # type: ignore[return-value]


def _quartics_at(joints, s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`QuarticTrajectory.sample` of two joints at one time s [s] in Python floats (the
    same Horner forms): (angle, velocity, acceleration) (2,) each."""
    out = []
    for j in joints:
        c0, c1, c2, c3, c4 = (float(c) for c in j.coefficients)
        out.append(((((c4 * s + c3) * s + c2) * s + c1) * s + c0,
                    ((4 * c4 * s + 3 * c3) * s + 2 * c2) * s + c1,
                    (12 * c4 * s + 6 * c3) * s + 2 * c2))
    return tuple(np.array([out[0][i], out[1][i]]) for i in range(3))  # type: ignore[return-value]


@dataclass(frozen=True)
class ArmState:
    """The arm at t: angles, velocities, accelerations (2,) each, and the running trajectories.

    When `running` is given the state at the switch time t_a is read from it (Fig. 9);
    otherwise the state at t is carried to t_a at constant acceleration (an arm at rest stays).
    """

    t: float
    angle: np.ndarray
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(2))
    acceleration: np.ndarray = field(default_factory=lambda: np.zeros(2))
    running: ArmTrajectory | None = None

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(angle, velocity, acceleration) (2,) each at time t ≥ self.t."""
        if self.running is not None and self.running.t_start <= t <= self.running.t_end:
            q, qd, qdd = self.running.sample(np.array(t))
            return np.asarray(q), np.asarray(qd), np.asarray(qdd)
        dt = t - self.t
        a, v, acc = (np.asarray(x, float) for x in (self.angle, self.velocity, self.acceleration))
        return a + v * dt + 0.5 * acc * dt * dt, v + acc * dt, acc.copy()

    def is_finite(self) -> bool:
        arrays = [np.asarray(x, float) for x in (self.angle, self.velocity, self.acceleration)]
        return all(a.shape == (2,) and bool(np.all(np.isfinite(a))) for a in arrays)


@dataclass(frozen=True)
class Plan:
    """A feasible batting state ξ = (φ1, φ2, ω1, ω2) at t* and the trajectories to it."""

    t0: float                        # the cycle's estimate time [s]
    t_star: float                    # batting time [s]
    phi: np.ndarray                  # (2,) [rad] φ1, φ2 at t*
    omega: np.ndarray                # (2,) [rad/s] ω1, ω2 at t*
    side: int                        # +1 front face, -1 back face
    contact_offset: float            # a [m], eq. (42)
    contact_point: np.ndarray        # (2,) c [m]
    normal: np.ndarray               # (2,) n̂ into the object
    contact_angle: float             # polar angle of n̂ in the object's body frame [rad]
    object_at_t_star: PredictedObject
    velocity_after: np.ndarray       # (2,) v_o⁺ [m/s]
    spin_after: float                # ω_o⁺ [rad/s]
    target: np.ndarray               # (2,) d [m]
    predicted_crossing: np.ndarray   # (2,) q at q_x = d_x under the planner's predictor [m]
    crossing_time: float             # [s] after t*
    trajectory: ArmTrajectory
    mode: str                        # "paper" | "region"
    region_area: float               # [rad²/s] area of Ξ found in (φ1, ω2)
    tries: int                       # batting times tried (Algorithm 1 lines 8-15)
    found: bool = True

    @property
    def miss(self) -> float:
        """q_y − d_y at the crossing [m]."""
        return float(self.predicted_crossing[1] - self.target[1])


@dataclass(frozen=True)
class NoPlan:
    """No feasible state in this cycle: the running trajectories are kept (Algorithm 1 l. 20)."""

    t0: float
    reason: Reason
    detail: str = ""
    tries: int = 0
    found: bool = False
