"""The demonstration behind `make demo`: one batting of the ping pong ball, planned by Algorithm 1.

This chains every layer, for real, on one throw of Section 8's first experiment (the ball to
the hanging board):

1. a throw from the launcher side, integrated with the full flight model (35);
2. camera frames rendered through the lens model, the ball detected in a tracking
   window, mapped to the work plane, and fed to the hybrid estimator (EKF);
3. from the estimate at `plan_time`, one planning cycle of Algorithm 1 (`wambat.planning`):
   t* initialised where the ball reaches the batting point's x, feasible poses (Section 4),
   the region of feasible states (Section 6; region mode by default, `planner_mode`), and the
   quartic swing (59) from the ready pose at rest, switching in at t_a = plan_time + τ_p;
4. the swing is checked by the dense validator and against ruckig, and its torques
   by inverse dynamics;
5. the strike is replayed with the true ball state and the arm's finite inertia
   (W = W_o + J M⁻¹ Jᵀ), and the ball's true flight decides the miss at the target.

Results: a JSON summary (its "plan" is `wambat.planning.report.result_summary`; see
docs/demo.md) and a PNG of the scene.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from wambat.config import load_camera, load_experiments, load_object
from wambat.errors import InputError, StateError
from wambat.output import Progress, save_figure

__all__ = ["DemoSettings", "run_demo"]


@dataclass(frozen=True)
class DemoSettings:
    object_name: str = "pingpong"
    target: str = "board"
    target_x: float = 2.5                    # [m] where the board hangs along its line
    launch: tuple[float, float] = (3.9, 0.35)  # [m] release point of the throw
    batting_point: tuple[float, float] = (0.30, 0.40)  # [m] where the throw is aimed
    batting_time: float = 0.75               # [s] time of flight to the batting point
    plan_time: float = 0.20                  # [s] time of the frame whose estimate is used
    ready_pose: tuple[float, float] = (0.0, 1.6)  # [rad] arm at rest before the swing
    predictor: str = "rk4"                   # the planner's post-impact task test (53)
    planner_mode: str = "region"             # the planner's search: "paper" | "region"
    seed: int = 7
    exposure: float = 1.0e-3                 # [s] shutter time (motion blur)


def _aim(obj, s: DemoSettings) -> tuple[np.ndarray, np.ndarray]:
    """Launch velocity that brings the ball from `launch` to `batting_point` in batting_time."""
    from scipy.optimize import least_squares

    from wambat.model.flight import simulate_reference

    p0 = np.array(s.launch)
    target = np.array(s.batting_point)

    def miss(v0):
        p, _ = simulate_reference(p0, v0, 0.0, obj.e_d, obj.e_m, np.array([s.batting_time]))
        return p[-1] - target

    guess = (target - p0) / s.batting_time + np.array([0.0, 0.5 * 9.81 * s.batting_time])
    return p0, least_squares(miss, guess, xtol=1e-12).x


def _perceive(obj, s: DemoSettings, p0, v0, rng, progress_enabled: bool = True) -> dict:
    """Render, detect and estimate frame by frame up to plan_time."""
    from wambat.estimation import HybridEstimator, HybridSettings
    from wambat.model.flight import simulate_reference
    from wambat.perception.appearance import appearance
    from wambat.perception.camera import Camera
    from wambat.perception.detect import detect_in_window
    from wambat.perception.tracker import tracking_window
    from wambat.sim.render import Pose, render_frame

    cam_cfg = load_camera()
    camera = Camera.from_config(cam_cfg)
    app = appearance(obj)
    t = np.arange(0.0, s.plan_time + 1e-9, cam_cfg.frame_period)
    p, v = simulate_reference(p0, v0, 0.0, obj.e_d, obj.e_m, t)
    est = HybridEstimator(HybridSettings.from_config(s.object_name))
    noise = math.sqrt(cam_cfg.measurement_noise)
    rows, estimate, first_converged = [], None, None
    progress = Progress("demo: frames", total=len(t), enabled=progress_enabled)
    for k, tk in enumerate(t):
        pose = Pose(position=tuple(p[k]), velocity=tuple(v[k]))
        window = tracking_window(camera, app, camera.project(p[k]), margin_px=24.0)
        frame = render_frame(camera, app, pose, window=window, exposure=s.exposure, rng=rng)
        det = detect_in_window(frame.image, camera, app, window, frame.origin)
        # The renderer models the lens exactly; the paper's R also covers calibration,
        # timing and lens errors, so that noise is added to each detection.
        z = np.array(det.position) + rng.normal(0.0, noise, 2) if det.found else None
        estimate = est.update(float(tk), z)
        if estimate.converged and first_converged is None:
            first_converged = k
        rows.append((det.found, z if z is not None else [math.nan] * 2))
        progress.update()
    found = np.array([r[0] for r in rows])
    meas = np.array([r[1] for r in rows])
    det_err = np.linalg.norm(meas[found] - p[found], axis=-1)
    if estimate is None:  # t holds at least the first frame (plan_time >= 0 is checked)
        raise StateError("demo: no camera frame before the plan time")
    t_full = np.linspace(0.0, s.batting_time, 200)
    return {
        "estimator": est, "estimate": estimate, "t": t, "true_p": p, "true_v": v, "meas": meas,
        "incoming": simulate_reference(p0, v0, 0.0, obj.e_d, obj.e_m, t_full)[0],
        "summary": {
            "frames": len(t), "detected": int(found.sum()),
            "detection_error_mm": {"median": 1e3 * float(np.median(det_err)),
                                   "max": 1e3 * float(np.max(det_err))},
            "converged_at_frame": first_converged,
            "position_error_mm": 1e3 * float(np.linalg.norm(estimate.position - p[-1])),
            "velocity_error_mm_s": 1e3 * float(np.linalg.norm(estimate.velocity - v[-1])),
            "position_sigma_mm": (1e3 * estimate.position_sigma).tolist(),
        },
    }


def _strike(arm, obj, phi, omega, a, side, n, ball_v, finite_arm: bool):
    """Object velocity after the strike for batches of arm states."""
    from wambat.model.impact import object_after_impact

    radius = obj.geometry["diameter"] / 2
    u_b = arm.contact_velocity(phi, omega, a, side, offset=arm.face_offset)
    r_o = -radius * n                                                    # contact − centre
    kw = {}
    if finite_arm:
        kw = {"J": arm.contact_jacobian(phi, a, side, offset=arm.face_offset),
              "M": arm.mass_matrix(phi)}
    return object_after_impact(ball_v, 0.0, obj.mass, obj.moment_of_inertia, r_o, n, u_b,
                               obj.friction, obj.restitution, **kw)


def _plan(arm, s: DemoSettings, estimate, target_x: float):
    """One cycle of Algorithm 1 (`wambat.planning`) from the estimate at plan_time."""
    from wambat.planning import ArmState, Planner, PlannerConfig, PlannerSettings

    settings = PlannerSettings(mode=s.planner_mode, predictor=s.predictor,
                               batting_x=s.batting_point[0])
    config = PlannerConfig.load(s.object_name, s.target, target_x, settings=settings, arm=arm)
    arm_state = ArmState(t=s.plan_time, angle=np.array(s.ready_pose))
    return config, Planner(config).plan(estimate, arm_state, s.plan_time)


def _swing(arm, s: DemoSettings, plan, tau: float) -> dict:
    """The plan's swing of both joints, checked densely, against ruckig, and for torque."""
    from wambat.trajectory import StartState, Terminal
    from wambat.trajectory.dense_check import dense_check
    from wambat.trajectory.torque import check_torque

    out: dict[str, Any] = {"tau_s": tau, "joints": []}
    joints: list[dict[str, Any]] = out["joints"]
    trajs = []
    for k in range(2):
        start = StartState(angle=s.ready_pose[k])
        term = Terminal(plan.phi[k], plan.omega[k])
        traj = plan.trajectory.joints[k]
        trajs.append(traj)
        report = dense_check(traj, arm.limits[k])
        worst = {name: float(np.max(r.violation)) for name, r in report.limits.items()}
        jerk = report.limits["jerk"]
        kinematic = ("angle", "velocity", "acceleration")
        joint: dict[str, Any] = {
            "dense_check_passes": all(worst[name] <= 0.0 for name in kinematic),
            "samples": report.samples,
            "worst_violation": {name: worst[name] for name in kinematic},
            # the paper's quartic has no jerk limit; the config's is ruckig's
            "peak_jerk": float(max(-np.min(jerk.min), np.max(jerk.max))),
            "jerk_limit": float(arm.limits[k].jerk[1])}
        joint["ruckig_min_duration_s"] = {
            "jerk_as_quartic": _ruckig_duration(start, term, tau, arm.limits[k], traj,
                                                max(joint["peak_jerk"], 1e-9)),
            "jerk_limit": _ruckig_duration(start, term, tau, arm.limits[k], traj,
                                           joint["jerk_limit"])}
        joints.append(joint)
    torque = check_torque(arm, trajs, duration=tau)
    out["peak_torque_Nm"] = torque.peak.tolist()
    out["torque_within_limits"] = bool(torque.ok)
    ts = np.linspace(0.0, tau, 401)
    out["_samples"] = np.stack([trajs[k].sample(ts)[0] for k in range(2)], axis=-1)
    return out


def _ruckig_duration(start, term, tau, limits, traj, jerk: float) -> float:
    """ruckig's time-optimal duration [s] to the quartic's terminal state and acceleration.

    With `jerk` at least the quartic's peak jerk it must not exceed τ (the quartic is one
    of the trajectories ruckig chooses among); NaN where ruckig fails.
    """
    from wambat.trajectory.ruckig_generator import min_durations

    accel_end = float(np.asarray(traj.sample(np.array([tau]))[2]).ravel()[-1])
    return float(min_durations(start, term, np.asarray(accel_end), limits, np.asarray(jerk)))


def run_demo(settings: DemoSettings | None = None, out_dir: Path | str = "out/demo",
             progress: bool = True) -> dict:
    """Run the demonstration; returns the summary and writes summary.json and scene.png."""
    from wambat.model.arm import load_arm
    from wambat.model.flight import simulate_reference
    from wambat.planning.report import result_summary
    from wambat.prediction import task_test

    s = settings or DemoSettings()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(s.seed)
    obj = load_object(s.object_name)
    targets = load_experiments().targets
    if s.target not in targets:
        raise InputError(f"target = {s.target!r} must be one of {sorted(targets)}")
    tgt = targets[s.target]
    target = np.array([s.target_x, tgt.y])
    arm = load_arm()

    p0, v0 = _aim(obj, s)
    seen = _perceive(obj, s, p0, v0, rng, progress)
    config, plan = _plan(arm, s, seen["estimate"], s.target_x)
    summary = {
        "scenario": {"object": s.object_name, "target": s.target, "target_point_m": target.tolist(),
                     "launch_m": list(s.launch), "launch_velocity_m_s": v0.tolist(),
                     "batting_time_s": s.batting_time, "plan_time_s": s.plan_time},
        "arm": {"l1": arm.l1, "l2": arm.l2, "phi_b": arm.phi_b, "l_b": arm.l_b},
        "perception": seen["summary"],
        "plan": result_summary(plan, config),
    }
    if plan.found:
        t_star = plan.t_star
        tau = t_star - plan.trajectory.t_start
        pred = plan.object_at_t_star
        true_p, true_v = simulate_reference(p0, v0, 0.0, obj.e_d, obj.e_m, np.array([t_star]))
        true_p, true_v = true_p[-1], true_v[-1]
        summary["prediction_at_batting"] = {
            "position_error_mm": 1e3 * float(np.linalg.norm(pred.position - true_p)),
            "velocity_error_mm_s": 1e3 * float(np.linalg.norm(pred.velocity - true_v))}
        swing = _swing(arm, s, plan, tau)
        summary["swing"] = {k: v for k, v in swing.items() if not k.startswith("_")}
        # Replay the strike with the true ball and the arm's finite inertia.
        radius = obj.geometry["diameter"] / 2
        normal = plan.normal
        a = plan.contact_offset
        contact = arm.contact_point(plan.phi, a, plan.side, offset=arm.face_offset)
        gap = float(np.dot(true_p - radius * normal - contact, normal))
        hit = _strike(arm, obj, plan.phi, plan.omega, a, plan.side, normal, true_v,
                      finite_arm=True)
        cross = task_test(true_p, hit.v, hit.omega, obj.e_d, obj.e_m, target, 2.0, predictor="rk4")
        rigid = _strike(arm, obj, plan.phi, plan.omega, a, plan.side, normal, true_v,
                        finite_arm=False)
        cross_rigid = task_test(true_p, rigid.v, rigid.omega, obj.e_d, obj.e_m, target, 2.0,
                                predictor="rk4")
        outcome = {"contact_gap_mm": 1e3 * gap,
                   "miss_dy_if_arm_were_rigid_m": (float(cross_rigid.dy)
                                                   if bool(cross_rigid.found) else None),
                   "v_after_m_s": np.asarray(hit.v).tolist(),
                   "reaches_target_line": bool(cross.found),
                   "miss_dy_m": float(cross.dy) if bool(cross.found) else None,
                   "hit_board": (bool(cross.found)
                                 and abs(float(cross.dy)) <= tgt.size["height"] / 2)}
        summary["outcome"] = outcome
        _scene_png(out / "scene.png", arm, obj, seen, plan, swing, true_p, hit, target, tgt)
        summary["scene_png"] = str(out / "scene.png")
    import json

    from wambat.output import to_jsonable, write_text

    write_text(out / "summary.json", json.dumps(to_jsonable(summary), indent=2) + "\n")
    summary["summary_json"] = str(out / "summary.json")
    return summary


def _scene_png(path, arm, obj, seen, plan, swing, true_p, hit, target, tgt) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from wambat.model.flight import simulate_reference

    fig, ax = plt.subplots(figsize=(11, 5.2), dpi=110)
    ax.plot(*seen["incoming"].T, "-", color="0.6", lw=1, label="incoming flight (true)")
    m = seen["meas"]
    ax.plot(m[:, 0], m[:, 1], ".", ms=3, color="tab:blue",
            label="detections used for the plan (+ noise R)")
    t_after = np.linspace(0.0, 1.2, 241)
    p_after, _ = simulate_reference(true_p, np.asarray(hit.v), float(np.asarray(hit.omega)),
                                    obj.e_d, obj.e_m, t_after)
    keep = p_after[:, 0] <= target[0] + 0.3
    ax.plot(*p_after[keep].T, "-", color="tab:green", lw=1.5, label="outgoing flight (true)")
    q = swing["_samples"]
    for i in np.linspace(0, len(q) - 1, 6).astype(int):
        _draw_arm(ax, arm, q[i], alpha=0.15 + 0.85 * i / (len(q) - 1), side=plan.side)
    ax.add_patch(plt.Circle(true_p, obj.geometry["diameter"] / 2, color="orange", zorder=5))
    h = tgt.size["height"]
    ax.plot([target[0], target[0]], [target[1] - h / 2, target[1] + h / 2], color="tab:red", lw=4,
            label=f"target: {tgt.name}")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    ax.set_title("wambat demo: ping pong ball batted to the board (open loop, one plan)")
    fig.tight_layout()
    save_figure(fig, path)  # through a temporary name: no half-written scene.png
    plt.close(fig)


def _draw_arm(ax, arm, phi, alpha: float, side: int) -> None:
    elbow = arm.l1 * np.array([math.cos(phi[0]), math.sin(phi[0])])
    mount = arm.link2_end(phi)
    t_hat = arm.tangent(phi, side)
    a_tip = -side * arm.l_b
    tip = mount + a_tip * t_hat
    ax.plot([0, elbow[0], mount[0]], [0, elbow[1], mount[1]], "-o", color="k", lw=2, ms=3,
            alpha=alpha)
    ax.plot([mount[0], tip[0]], [mount[1], tip[1]], "-", color="saddlebrown", lw=4, alpha=alpha)
