"""The planner's figures: the feasible region Ξ (Fig. 11) and the plans over a flight (Fig. 12).

- `region_figure`: one planning cycle of a simulated throw; at the batting time the planner
  chose, the whole region Ξ in the (φ1, ω2) plane from region mode (every cell, coloured by
  its ω1), the paper mode's tracked intervals [η_a, η_b] at each φ1(s_j), its choice (65)
  and the region mode's innermost choice.
- `history_figure`: Algorithm 1 over one simulated flight, the estimate from the hybrid
  estimator fed with noisy measurements (R of config/camera.toml), one cycle per frame
  once converged; the planned (φ1, ω2) coloured by the frame's time, as Fig. 12.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

from wambat.config import load_camera
from wambat.model.flight import simulate_reference
from wambat.output import Progress, save_figure
from wambat.planning import (
    ArmState,
    NoPlan,
    ObjectState,
    Plan,
    Planner,
    PlannerConfig,
    PlannerSettings,
    Replanner,
)
from wambat.planning.search import paper_search, region_search
from wambat.planning.stopping import stoppable_space

__all__ = ["history_figure", "region_figure"]

READY = (0.0, 1.6)
LAUNCH = (3.9, 0.35)
SCENARIOS = {"pingpong": ("board", 2.5, (0.30, 0.40), 0.0),
             "dumbbell": ("pins", 2.6, (0.40, 0.60), 0.0),
             "square": ("net", 2.7, (0.40, 0.60), -2.0)}
FLIGHT_TIME = 0.75


def _throw(obj, point, omega):
    p0, target = np.array(LAUNCH), np.array(point)

    def miss(v0):
        return simulate_reference(p0, v0, omega, obj.e_d, obj.e_m,
                                  np.array([FLIGHT_TIME]))[0][-1] - target

    guess = (target - p0) / FLIGHT_TIME + np.array([0.0, 0.5 * 9.81 * FLIGHT_TIME])
    return p0, least_squares(miss, guess, xtol=1e-12).x


def _planner(object_name: str, settings: PlannerSettings) -> tuple[Planner, tuple]:
    target, x, point, omega = SCENARIOS[object_name]
    return Planner(PlannerConfig.load(object_name, target, x, settings=settings)), \
        (point, omega)


def region_figure(object_name: str, t0: float, path: str | Path, contact_samples: int = 60,
                  omega2_samples: int = 60) -> dict:
    """Fig. 11 for the throw of `object_name` planned at t0 [s]; returns the figures."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    settings = PlannerSettings(mode="region", contact_samples=contact_samples,
                               omega2_samples=omega2_samples)
    pl, (point, omega) = _planner(object_name, settings)
    obj = pl.config.obj
    p0, v0 = _throw(obj, point, omega)
    p, v = simulate_reference(p0, v0, omega, obj.e_d, obj.e_m, np.array([t0]))
    state = ObjectState(t=t0, position=p[0], velocity=v[0], theta=omega * t0, omega=omega)
    arm = ArmState(t=t0, angle=np.array(READY))
    plan = pl.plan(state, arm, t0)
    if not isinstance(plan, Plan):
        raise RuntimeError(f"no plan for the {object_name} at t0 = {t0}: {plan.reason.name}")
    t_a = t0 + pl.config.tau_p
    space = pl.space_at(plan.object_at_t_star, pl._start(arm, t_a), t_a)
    if isinstance(space, NoPlan):
        raise RuntimeError(f"no state space at t* = {plan.t_star}: {space.reason.name}")
    # the planner searches only the ω2 joint 2 can stop from (stopping.stoppable_space): Ξ of
    # the sixteen constraints is drawn in grey, the cut region and both modes' runs and
    # choices as the planner finds them
    full = region_search(space)
    cut, kept = stoppable_space(space, pl.stop_limits)
    space = cut if kept else space
    region, paper = region_search(space), paper_search(space)
    fig, ax = plt.subplots(figsize=(7.5, 5.5), dpi=120)
    all_found = full.cells_found
    ax.scatter(space.poses.phi[full.cells_pose[all_found], 0], full.cells_omega2[all_found],
               s=9, color="0.82", label=f"Ξ, sixteen constraints ({all_found.sum()} cells)")
    phi1 = space.poses.phi[region.cells_pose, 0]
    found = region.cells_found
    sc = ax.scatter(phi1[found], region.cells_omega2[found], c=region.cells_omega1[found],
                    s=9, cmap="viridis",
                    label=f"region mode: Ξ that joint 2 can stop from ({found.sum()} cells)")
    fig.colorbar(sc, ax=ax, label="ω1 at t* [rad/s]")
    for k, run in enumerate(paper.runs):
        x = space.poses.phi[run.poses, 0]
        ax.vlines(x, run.eta_a, run.eta_b, color="tab:red", lw=1.2,
                  label="paper mode: [η_a, η_b] at φ1(s_j)" if k == 0 else "_nolegend_")
    marks = [(paper.choice, "paper choice (65)", "X", "tab:red"),
             (region.choice, "region choice (innermost)", "*", "tab:orange")]
    chosen = {}
    for choice, label, marker, color in marks:
        if choice is not None:
            x = float(space.poses.phi[choice.pose, 0])
            ax.plot(x, choice.omega2, marker, ms=14, color=color, mec="k", label=label)
            chosen[label] = [x, choice.omega2, choice.omega1]
    ax.set_xlabel("φ1 at t* [rad]")
    ax.set_ylabel("ω2 at t* [rad/s]")
    ax.set_title(f"Feasible states Ξ: {object_name}, cycle at t0 = {t0:.4f} s, "
                 f"t* = {plan.t_star:.4f} s")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
    return {"figure": str(path), "t_star": plan.t_star, "region_area": region.area,
            "unstopped_region_area": full.area,
            "paper_area": paper.area, "region_cells_found": int(found.sum()),
            "paper_runs": len(paper.runs), "choices_phi1_omega2_omega1": chosen}


def history_figure(object_name: str, path: str | Path, mode: str = "region", seed: int = 42,
                   t_first: float = 0.10, progress: bool = True, contact_samples: int = 30,
                   omega2_samples: int = 30) -> dict:
    """Fig. 12: the planned (φ1, ω2) per frame over one flight with estimation noise."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from wambat.estimation import HybridEstimator, HybridSettings

    settings = PlannerSettings(mode=mode, contact_samples=contact_samples,
                               omega2_samples=omega2_samples)
    pl, (point, omega) = _planner(object_name, settings)
    obj, cam = pl.config.obj, load_camera()
    rng = np.random.default_rng(seed)
    p0, v0 = _throw(obj, point, omega)
    frames = np.arange(0.0, FLIGHT_TIME, cam.frame_period)
    p, _ = simulate_reference(p0, v0, omega, obj.e_d, obj.e_m, frames)
    est = HybridEstimator(HybridSettings.from_config(object_name))
    noise = math.sqrt(cam.measurement_noise)
    loop = Replanner(pl, READY)
    rows: list[tuple[int, float, float, float]] = []
    fails: dict[str, int] = {}
    bar = Progress("plan-history", total=len(frames), enabled=progress)
    for k, t0 in enumerate(frames):
        angle = omega * t0 + rng.normal(0.0, math.radians(1.5)) if obj.shape != "ball" else None
        e = est.update(float(t0), p[k] + rng.normal(0.0, noise, 2), angle)
        bar.update()
        if t0 < t_first or not e.converged or loop.finished(float(t0)):
            continue
        result = loop.cycle(e, float(t0))
        if isinstance(result, Plan):
            rows.append((k, t0, result.phi[0], result.omega[1]))
        else:
            fails[result.reason.name] = fails.get(result.reason.name, 0) + 1
    bar.close()
    fig, ax = plt.subplots(figsize=(7.5, 5.5), dpi=120)
    if rows:
        r = np.array(rows)
        ax.plot(r[:, 2], r[:, 3], "-", color="0.7", lw=0.8)
        sc = ax.scatter(r[:, 2], r[:, 3], c=r[:, 1], cmap="coolwarm", s=22, zorder=3)
        fig.colorbar(sc, ax=ax, label="frame time t0 [s]")
        ax.plot(r[0, 2], r[0, 3], "o", ms=10, mfc="none", mec="tab:green", label="first plan")
        ax.plot(r[-1, 2], r[-1, 3], "o", ms=10, mfc="none", mec="tab:red", label="last plan")
        ax.legend(fontsize=8)
    ax.set_xlabel("φ1 at t* [rad]")
    ax.set_ylabel("ω2 at t* [rad/s]")
    ax.set_title(f"Planned states over one flight: {object_name}, {mode} mode "
                 f"({len(rows)} plans)")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
    return {"figure": str(path), "mode": mode, "plans": len(rows), "no_plan": fails,
            "frames_planned": len(rows) + sum(fails.values()),
            "phi1_range": [float(min(r[2] for r in rows)), float(max(r[2] for r in rows))]
            if rows else None}
