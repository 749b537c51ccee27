"""The record of one simulated throw (issue 14's episode fields) and its failure causes.

`Episode.record()` is one line of `episodes.jsonl`: `seed`, `object` (name, mass, moment of
inertia), `target` (kind, position), `true_coefficients` (e_d, e_m, e, μ and the rest of the
drawn world), `outcome` (success, the crossing or landing point, the failure cause), for a
strike `impact` (time, contact point, normal, offset, relative velocity, W, impulse, object
before and after), and the plan's predicted crossing beside the simulated one. The sampled
time series (`EpisodeSeries`) are written by the campaign to a file the record names.
SI units, the paper's world frame.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np

from wambat.sim.contact import Strike
from wambat.sim.targets import Judgement

__all__ = ["Episode", "EpisodeSeries", "Failure", "plan_record"]


class Failure(str, enum.Enum):
    """Why a throw missed (issue 14's causes)."""

    NO_FEASIBLE_STATE = "no_feasible_state"
    PLAN_TOO_LATE = "plan_too_late"
    TORQUE_SATURATION = "torque_saturation"
    TRACKING_ERROR = "tracking_error"
    PREDICTION_ERROR = "prediction_error"
    MISSED_CONTACT = "missed_contact"
    SECOND_CONTACT = "second_contact"


@dataclass(frozen=True)
class EpisodeSeries:
    """Sampled time series of one throw (arrays; SI units)."""

    tick_t: np.ndarray          # (N,) control ticks [s]
    arm_angle: np.ndarray       # (N, 2) actual φ [rad]
    arm_velocity: np.ndarray    # (N, 2) actual ω [rad/s]
    ref_angle: np.ndarray       # (N, 2) planned (reference) φ [rad]
    ref_velocity: np.ndarray    # (N, 2) [rad/s]
    torque: np.ndarray          # (N, 2) applied [N m]
    frame_t: np.ndarray         # (K,) exposure times [s]
    object_position: np.ndarray  # (K, 2) true centre at the frames [m]
    estimate_position: np.ndarray  # (K, 2) estimated centre [m] (NaN before initialized)
    estimate_velocity: np.ndarray  # (K, 2) [m/s]

    def to_dict(self) -> dict:
        return {k: np.asarray(getattr(self, k)).tolist() for k in self.__dataclass_fields__}


@dataclass(frozen=True)
class Episode:
    """One throw from launch to the target."""

    seed: int
    index: int
    object: dict
    target: dict
    true_coefficients: dict
    judgement: Judgement | None
    failure: Failure | None
    strike: Strike | None
    second_contact: float | None          # [s] time of a second touch, if any
    planned_crossing: list | None         # the last plan's predicted crossing q (2,) [m]
    simulated_crossing: list | None       # the true post-impact flight at x = d_x [m]
    plans: int                            # cycles that returned a plan
    no_plans: dict                        # NoPlan reason -> count
    saturated_ticks: int
    max_tracking_error: float             # [rad] over the swing, before the strike
    redraws: int
    camera_mode: str
    # at the strike: the reference (planned) and the actual joint angles [rad] and velocities
    strike_tracking: dict | None = None
    # the start: rule (closed_loop.REST_RULES), the rest pose [rad], and for "ready" the ready
    # motion (decided_at: the estimate's time, target [rad], start, end [s]; None: none built)
    rest: dict | None = None
    # the last plan switched in: t0, t*, the object predicted at t* (position, velocity, angle,
    # spin), the planned contact point, normal, v_o⁺ and ω_o⁺ (`plan_record`)
    last_plan: dict | None = None
    series: EpisodeSeries | None = field(default=None, repr=False)

    @property
    def success(self) -> bool:
        return self.failure is None and self.judgement is not None and self.judgement.success

    def record(self, series_file: str | None = None) -> dict:
        """The JSON-able episode (one line of episodes.jsonl)."""
        outcome = {"success": self.success,
                   "failure_cause": None if self.failure is None else self.failure.value,
                   **({} if self.judgement is None else {
                       "point": self.judgement.record()["point"], "miss": self.judgement.miss,
                       "ring": self.judgement.ring})}
        return {"seed": self.seed, "index": self.index, "object": self.object,
                "target": self.target, "true_coefficients": self.true_coefficients,
                "outcome": outcome,
                "impact": None if self.strike is None else self.strike.record(),
                "second_contact": self.second_contact,
                "planned_crossing": self.planned_crossing,
                "simulated_crossing": self.simulated_crossing,
                "plans": self.plans, "no_plans": self.no_plans,
                "saturated_ticks": self.saturated_ticks,
                "max_tracking_error": self.max_tracking_error, "redraws": self.redraws,
                "camera_mode": self.camera_mode, "strike_tracking": self.strike_tracking,
                "rest": self.rest, "last_plan": self.last_plan, "series_file": series_file}


def plan_record(plan) -> dict | None:
    """The last plan switched in (a `wambat.planning.Plan`): its estimate time t0, t*, the
    object it predicted at t* and the strike it planned; None without one (or for a planner
    whose plan does not say these)."""
    ob = getattr(plan, "object_at_t_star", None)
    if ob is None:
        return None
    return {"t0": float(plan.t0), "t_star": float(plan.t_star),
            "object_at_t_star": {"position": np.asarray(ob.position, float).tolist(),
                                 "velocity": np.asarray(ob.velocity, float).tolist(),
                                 "angle": float(ob.theta), "spin": float(ob.omega)},
            "contact_point": np.asarray(plan.contact_point, float).tolist(),
            "normal": np.asarray(plan.normal, float).tolist(),
            "velocity_after": np.asarray(plan.velocity_after, float).tolist(),
            "spin_after": float(plan.spin_after)}

