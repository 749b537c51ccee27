"""A cycle's result as plain JSON-able data (for `wambat plan --json`, the demo, the bench).

Top-level keys: found, reason, t_star, phi [φ1, φ2], omega [ω1, ω2], side, contact_point,
normal, object_at_t_star (position, velocity, angle, spin), object_after_impact (velocity,
spin), target_point, predicted_crossing, and the settings used (mode, predictor, generator,
inertia, limits, the coefficients e_d, e_m, e, μ). Units SI, the paper's world frame.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from wambat.planning.planner import PlannerConfig
from wambat.planning.types import NoPlan, Plan

__all__ = ["result_summary"]


def _list(x: np.ndarray) -> list[float]:
    return [float(v) for v in np.asarray(x, dtype=float).ravel()]


def result_summary(result: Plan | NoPlan, config: PlannerConfig) -> dict[str, Any]:
    """The JSON-able summary of a `Plan` or `NoPlan` with the settings of `config`."""
    s, o = config.settings, config.obj
    settings = {"mode": s.mode, "predictor": s.predictor,
                "incoming_predictor": s.incoming_predictor, "generator": s.generator,
                "inertia": s.inertia, "limits": s.limits,
                "contact_samples": s.contact_samples, "omega2_samples": s.omega2_samples,
                "omega1_intervals": s.omega1_intervals,
                "e_d": o.e_d, "e_m": o.e_m, "e": o.restitution, "mu": o.friction,
                "object": o.name, "tau_p": config.tau_p}
    if isinstance(result, NoPlan):
        return {"found": False, "reason": result.reason.name, "reason_text": result.reason.value,
                "detail": result.detail, "tries": result.tries, "t0": result.t0,
                "t_star": None, "phi": None, "omega": None, "side": None,
                "contact_point": None, "normal": None, "object_at_t_star": None,
                "object_after_impact": None, "target_point": _list(config.target),
                "predicted_crossing": None, **settings}
    p, ob = result, result.object_at_t_star
    traj = p.trajectory
    return {
        "found": True, "reason": None, "t0": p.t0, "t_star": p.t_star, "tries": p.tries,
        "phi": _list(p.phi), "omega": _list(p.omega),
        "side": "front" if p.side > 0 else "back", "contact_offset": p.contact_offset,
        "contact_point": _list(p.contact_point), "normal": _list(p.normal),
        "contact_normal_angle_body": p.contact_angle,
        "object_at_t_star": {"position": _list(ob.position), "velocity": _list(ob.velocity),
                             "angle": ob.theta, "spin": ob.omega},
        "object_after_impact": {"velocity": _list(p.velocity_after), "spin": p.spin_after},
        "target_point": _list(p.target), "predicted_crossing": _list(p.predicted_crossing),
        "predicted_miss_m": p.miss, "crossing_time_s": p.crossing_time,
        "region_area": p.region_area,
        "trajectory": {"t_switch": traj.t_start, "t_end": traj.t_end,
                       "generator": traj.generator},
        **settings,
    }
