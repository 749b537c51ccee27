"""Builders of a `SwingScene` from the typed results of the other layers.

- `scene_from_plan(plan, ...)`: from a planner's `Plan` (`wambat.planning`): its trajectories
  (59) from t_a to t*, the batting state ξ, contact point and normal, the object predicted at t*
  and after the impact (v_o⁺, ω_o⁺), the target d. The swing after t* is the viewer's stop
  (`wambat.viewer.follow_through`).
- `incoming_from_estimator`: the estimated incoming flight from the estimate's time to t*, with
  the 1-σ position uncertainty of the propagated covariance (Section 3.2, (88)-(89)).
- `outgoing_flight`: the predicted post-impact flight, eq. (35) integrated from t*.

Samples lie on the 2 ms knots t_a + k·2 ms; the object's pose at a knot is read from the
incoming path before t* and from the outgoing one after it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from wambat.config import ObjectConfig, load_experiments
from wambat.errors import InputError
from wambat.perception.appearance import Appearance
from wambat.viewer.follow_through import stop_motion
from wambat.viewer.scene import KNOT, FlightPath, SwingScene, TargetPlacement

__all__ = ["NoSwing", "incoming_from_estimator", "outgoing_flight", "place_target",
           "scene_from_plan"]

FOLLOW_HOLD = 0.1          # [s] the scene continues this long after the arm has stopped
OUTGOING_HORIZON = 1.5     # [s] longest post-impact flight drawn
_BEYOND_TARGET = 0.3       # [m] the outgoing flight is drawn this far past the target's x


@dataclass(frozen=True)
class NoSwing:
    """No swing to show, and why (the planner's reason or the demo's)."""

    reason: str


def place_target(name: str, x: float | None = None) -> TargetPlacement:
    """The experiment's target `name` at x [m] (default: the middle of its x_range)."""
    targets = load_experiments().targets
    if name not in targets:
        raise InputError(f"target = {name!r} must be one of {sorted(targets)}")
    tgt = targets[name]
    return TargetPlacement(tgt, 0.5 * sum(tgt.x_range) if x is None else float(x))


def incoming_from_estimator(estimator: Any, t0: float, t_star: float,
                            predictor: str | None = None) -> FlightPath:
    """The estimator's predicted flight on the knots from t0 to t* (and t* itself), with σ.

    estimator: a `wambat.estimation.HybridEstimator` whose last frame is at t0 [s];
    sigma: sqrt of the diagonal of the propagated position covariance [m].
    """
    times = np.append(np.arange(t0, t_star, KNOT), t_star)
    preds = [estimator.predict(float(t), predictor) for t in times]
    pos = np.array([p.position for p in preds])
    sigma = np.sqrt(np.maximum([np.diag(p.covariance)[:2] for p in preds], 0.0))
    return FlightPath(times, pos, sigma, label="estimated incoming flight")


def outgoing_flight(position: np.ndarray, velocity: np.ndarray, spin: float, obj: ObjectConfig,
                    t_star: float, target: TargetPlacement) -> FlightPath:
    """The object's flight after t* from (position, v_o⁺, ω_o⁺), eq. (35) (accurate reference),
    on the knots until it passes the target's x by 0.3 m or falls 1.5 s."""
    from wambat.model.flight import simulate_reference

    s = np.arange(0.0, OUTGOING_HORIZON + KNOT / 2, KNOT)
    p, _ = simulate_reference(np.asarray(position, float), np.asarray(velocity, float),
                              float(spin), obj.e_d, obj.e_m, s)
    beyond = np.nonzero(p[:, 0] > target.x + _BEYOND_TARGET)[0]
    end = int(beyond[0]) + 1 if beyond.size else len(s)
    return FlightPath(t_star + s[:max(end, 2)], p[:max(end, 2)], label="predicted outgoing flight")


def _joint_samples(plan: Any, arm: Any) -> tuple[np.ndarray, np.ndarray]:
    """Knot times (K,) from t_a to the end of the follow-through and the angles (K, 2)."""
    traj, t_star = plan.trajectory, float(plan.t_star)
    t_a = float(traj.t_start)
    q_end, w_end, a_end = (np.asarray(x, float) for x in traj.sample(np.array(t_star)))
    stops = [stop_motion(float(q_end[k]), float(w_end[k]), float(a_end[k]), arm.limits[k])
             for k in range(2)]
    t_end = t_star + max(s.duration for s in stops) + FOLLOW_HOLD
    t = t_a + KNOT * np.arange(int(np.floor((t_end - t_a) / KNOT)) + 1)
    phi = np.empty((len(t), 2))
    before = t <= t_star
    phi[before] = traj.sample(t[before])[0]
    for k, stop in enumerate(stops):
        phi[~before, k] = stop.sample(t[~before] - t_star)[0]
    return t, phi


def scene_from_plan(plan: Any, arm: Any, obj: ObjectConfig, appearance: Appearance,
                    target: TargetPlacement, incoming: FlightPath,
                    source: str = "planner") -> SwingScene:
    """The scene of a `wambat.planning.Plan` (read by field: trajectory, t_star, contact_point,
    normal, side, object_at_t_star, velocity_after, spin_after).

    incoming: the estimated incoming flight up to t* (`incoming_from_estimator`).
    """
    t, phi = _joint_samples(plan, arm)
    t_star = float(plan.t_star)
    at_star = plan.object_at_t_star
    outgoing = outgoing_flight(at_star.position, plan.velocity_after, plan.spin_after, obj,
                               t_star, target)
    before = t <= t_star
    pos = np.empty((len(t), 2))
    for k in range(2):
        pos[before, k] = np.interp(t[before], incoming.t, incoming.position[:, k])
        pos[~before, k] = np.interp(t[~before], outgoing.t, outgoing.position[:, k])
    theta0, spin_in = float(at_star.theta), float(getattr(at_star, "omega", 0.0))
    angle = np.where(before, theta0 + spin_in * (t - t_star),
                     theta0 + float(plan.spin_after) * (t - t_star))
    return SwingScene(t=t, phi=phi, object_position=pos, object_angle=angle, t_star=t_star,
                      contact_point=np.asarray(plan.contact_point, float),
                      contact_normal=np.asarray(plan.normal, float), side=int(plan.side),
                      appearance=appearance, target=target, incoming=incoming,
                      outgoing=outgoing, source=source)
