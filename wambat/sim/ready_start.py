"""The honest start: a neutral rest pose, then a ready motion chosen from the estimate.

Beyond the paper (Section 8's operator chose the start pose per throw; `sim.rest`'s rules
stand in for that operator by looking at the throw's *true* path). Here nothing looks at the
true flight:

1. before the throw the arm rests at `NEUTRAL_POSE`, the same for every throw;
2. at the first converged estimate (Algorithm 1 line 6) the object's path is predicted from
   that estimate alone (`PredictedPath`: the flight model the planner believes, Table 2's
   e_d, e_m, constant spin) and the ready target is chosen on it by `sim.rest.ready_pose`:
   the candidates clear of the *predicted* path, in order of travel time to the feasible
   poses where the predicted path crosses the batting line, the first from which the
   planner, given the *estimate*, finds a plan when the arm would arrive there at rest
   (`estimate_probe`; at most `sim.rest.MAX_PROBES` per list);
3. the arm moves there along the time-optimal ready motion (`wambat.trajectory.ready`,
   toppra: velocity, acceleration and torque limits, from rest to rest), starting when that
   frame's image arrives; every frame the planner plans from the moving arm's state at t_a,
   and the first plan switches in continuously from it (Algorithm 1 line 18).

`NEUTRAL_POSE` was chosen once, offline, on seed 0's first 30 throws of each object (never
seed 14, the campaigns' seed): of the 35 candidates of `sim.rest`, the one with the smallest
mean travel time to those throws' batting poses — (0, 2.4) for the dumbbell, second for the
ball and the square (mean 0.096–0.098 s), upper arm level, forearm wound up.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from wambat.config import ObjectConfig
from wambat.errors import InputError
from wambat.model.arm import Arm
from wambat.sim.arm import JointReference
from wambat.sim.rest import REST_CANDIDATES, batting_poses, ready_pose
from wambat.sim.shapes import Shape

__all__ = ["NEUTRAL_POSE", "PredictedPath", "ReadyReference", "ReadyStart", "estimate_probe",
           "rest_to_rest_time"]

NEUTRAL_POSE = (0.0, 2.4)   # [rad] the rest pose of every throw (module docstring)
READY_WINDOW = 0.4          # [s] the ready target keeps clear of the path until zone time + this
PATH_HORIZON = 1.2          # [s] the predicted path is followed this long after the estimate
LIMIT_SHARE = 0.95          # the ready motion's share of the velocity and acceleration limits
MARGINS = (0.05, 0.1, 0.2)  # toppra's limit margins tried in turn until the dense check passes


@dataclass(frozen=True)
class _Start:
    t: float


class PredictedPath:
    """The path predicted from one estimate with `FlightSegment`'s reading API (`start.t`,
    `t_end`, `states(t)` (n, 6): x, y, v_x, v_y, θ_o, ω_o [m, m/s, rad, rad/s]).

    state: the planner's `ObjectState` at t0; predictor: a `FlightPredictor` (the position and
    velocity); the rotation at constant spin, θ_o(t) = θ_o + ω_o (t − t0), as the planner
    extrapolates it (Algorithm 1 line 10). Times before t0 read the state at t0.
    """

    def __init__(self, state: Any, predictor: Any, e_d: float, e_m: float,
                 horizon: float = PATH_HORIZON):
        self.state, self.predictor, self.e_d, self.e_m = state, predictor, e_d, e_m
        self.start = _Start(float(state.t))
        self.t_end = float(state.t) + float(horizon)

    def states(self, t: np.ndarray) -> np.ndarray:
        dt = np.clip(np.asarray(t, dtype=float) - self.start.t, 0.0, self.t_end - self.start.t)
        s = self.state
        p, v = self.predictor.predict(np.asarray(s.position, float), np.asarray(s.velocity, float),
                                      float(s.omega), self.e_d, self.e_m, dt)
        out = np.empty(dt.shape + (6,))
        out[..., 0:2], out[..., 2:4] = p, v
        out[..., 4] = s.theta + s.omega * dt
        out[..., 5] = s.omega
        return out

    def crossing_time(self, x: float, step: float = 1e-3) -> float | None:
        """First time [s] the predicted centre reaches x ≤ `x` [m]; None if it never does."""
        t = np.arange(self.start.t, self.t_end, step)
        k = np.flatnonzero(self.states(t)[:, 0] <= x)
        return float(t[k[0]]) if k.size else None


def rest_to_rest_time(start: np.ndarray, target: np.ndarray, velocity: np.ndarray,
                      acceleration: np.ndarray) -> float:
    """The slowest joint's bang-bang time [s] from rest to rest over |target − start| (2,)
    [rad] at the velocity and acceleration bounds (2,) [rad/s, rad/s²]: 2 √(Δ/a) when the
    peak v stays below v (Δ ≤ v²/a), else Δ/v + v/a."""
    d = np.abs(np.asarray(target, float) - np.asarray(start, float))
    v, a = np.asarray(velocity, float), np.asarray(acceleration, float)
    t = np.where(d <= v * v / a, 2.0 * np.sqrt(d / a), d / v + v / a)
    return float(np.max(t))


def estimate_probe(planner: Any, state: Any, start: np.ndarray, bounds: tuple[np.ndarray,
                   np.ndarray]):
    """pose (2,) [rad] -> whether `planner.plan` finds a plan from the estimate `state` (its
    `ObjectState` at t0) with the arm at rest at that pose from the time it would get there
    from `start` (t0 + `rest_to_rest_time`; bounds: the velocity and acceleration bounds)."""
    from wambat.planning.types import ArmState

    def probe(pose: np.ndarray) -> bool:
        t = float(state.t) + rest_to_rest_time(start, pose, *bounds)
        arm_state = ArmState(t=t, angle=np.asarray(pose, dtype=float).copy(),
                             velocity=np.zeros(2), acceleration=np.zeros(2), running=None)
        return bool(getattr(planner.plan(state, arm_state, t), "found", False))

    return probe


class ReadyReference:
    """The ready motion as the controller's reference: rest at the start pose until
    `t_start` [s], the `ReadyTrajectory` over [t_start, t_end], rest at the target after."""

    def __init__(self, t_start: float, trajectory: Any):
        self.t_start, self.trajectory = float(t_start), trajectory
        self.t_end = self.t_start + float(trajectory.duration)
        self.target = np.asarray(trajectory.sample(trajectory.duration)[0], dtype=float)

    def at(self, t: float) -> JointReference:
        if t >= self.t_end:
            return JointReference(self.target.copy())
        q, qd, qdd = self.trajectory.sample(max(t - self.t_start, 0.0))
        if t < self.t_start:
            return JointReference(np.asarray(q, float))
        return JointReference(np.asarray(q, float), np.asarray(qd, float),
                              np.asarray(qdd, float))


class ReadyStart:
    """Chooses the ready target from the first converged estimate and builds its motion.

    arm: the planner's arm model (limits, inverse dynamics for the ready motion's torques);
    obj, shape: the object's configuration and true shape (its size, as the operator knows
    it); planner: a planner of the throw's own configuration for the probes (None: no
    probing; a planner without `predictor` is probed not, and the path is rk4's); batting_x:
    the planner's batting line [m].
    """

    def __init__(self, arm: Arm, obj: ObjectConfig, shape: Shape, planner: Any,
                 batting_x: float, candidates=REST_CANDIDATES):
        from wambat.prediction import get_predictor

        self.arm, self.obj, self.shape, self.batting_x = arm, obj, shape, float(batting_x)
        self.candidates = candidates
        self.planner = planner if hasattr(planner, "predictor") else None
        self.predictor = (self.planner.predictor if self.planner is not None
                          else get_predictor("rk4"))
        vmax = [min(-lim.velocity[0], lim.velocity[1]) for lim in arm.limits]
        amax = [min(-lim.acceleration[0], lim.acceleration[1]) for lim in arm.limits]
        self.bounds = (LIMIT_SHARE * np.array(vmax, float), LIMIT_SHARE * np.array(amax, float))

    def target(self, estimate: Any, start: np.ndarray) -> np.ndarray:
        """The ready target (2,) [rad] for the arm at rest at `start` (2,), from `estimate`
        (a converged `Estimate` or `ObjectState`) only."""
        from wambat.planning.types import ObjectState

        state = estimate if isinstance(estimate, ObjectState) else \
            ObjectState.from_estimate(estimate)
        if self.obj.shape == "ball":
            state = state.without_rotation()
        if not state.is_finite():
            raise InputError(f"estimate at t = {state.t!r} is not finite: no ready target")
        path = PredictedPath(state, self.predictor, self.obj.e_d, self.obj.e_m)
        batting = batting_poses(self.arm, self.obj, path, self.batting_x)
        zone = path.crossing_time(self.batting_x)
        t_end = path.t_end if zone is None else min(zone + READY_WINDOW, path.t_end)
        probe = (None if self.planner is None else
                 estimate_probe(self.planner, state, start, self.bounds))
        return ready_pose(self.arm, self.candidates, path, self.shape, t_end, batting, probe)

    def motion(self, t_start: float, start: np.ndarray, target: np.ndarray
               ) -> ReadyReference | None:
        """The ready motion from rest at `start` to rest at `target` (2,) [rad] from t_start
        [s]; None when there is nothing to move (within 1 µrad) or no motion within the
        limits (toppra's failure or the dense check's at every margin of `MARGINS`: toppra
        holds its limits at its grid points only, and between them the acceleration can
        overshoot the 5 % margin, e.g. J2 by 1 % from (0, 2.4) to (−0.15, 1.2))."""
        from wambat.trajectory.ready import ReadySettings, ready_motion

        if float(np.max(np.abs(np.asarray(target) - np.asarray(start)))) < 1e-6:
            return None
        for margin in MARGINS:
            try:
                motion = ready_motion(self.arm, np.asarray(start, float),
                                      np.asarray(target, float),
                                      settings=ReadySettings(margin=margin))
            except InputError:
                return None
            if motion.trajectory.ok and math.isfinite(motion.duration):
                return ReadyReference(t_start, motion.trajectory)
        return None
