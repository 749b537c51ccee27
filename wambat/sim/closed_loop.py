"""The closed loop over one throw (Section 7's cycle in the simulated world of issue 14).

Launch (`throws`) → camera frames (`camera`: measurement or rendered) → the hybrid estimator
(`wambat.estimation.HybridEstimator`, Section 3.2) → one planning cycle per frame
(`planner.plan(estimate, arm_state, t0)`, Algorithm 1; t0 is the frame's exposure time and
the planner switches at t_a = t0 + τ_p) → the plan's `trajectory` switched in at the frame's
true arrival time → the true arm tracking it at 500 Hz (`arm.SimulatedArm`) → contact found
by continuous collision checking each tick (`contact.first_contact`) and resolved by the
arm-inclusive Stronge impact with the true e, μ → the true post-impact flight judged at the
target (`targets.judge`); a second touch within `POST_STRIKE_WATCH` is reported. Returns an
`Episode`. The planner is anything with that `plan` method returning an object with
`found`, and, when found, `trajectory` (`sample(t)`, `t_start`, `t_end`) and
`predicted_crossing`; `default_planner` builds `wambat.planning.Planner`.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from wambat.config import ObjectConfig, Target, load_camera, load_experiments, load_object
from wambat.errors import InputError
from wambat.model.arm import Arm
from wambat.sim.arm import JointReference, SimulatedArm
from wambat.sim.camera import CAMERA_MODES, SimCamera, frame_times
from wambat.sim.commit import may_commit
from wambat.sim.contact import ArmMotion, bat_shape, first_contact, resolve_strike
from wambat.sim.episode import Episode, EpisodeSeries, Failure, plan_record
from wambat.sim.flight import fly
from wambat.sim.noise import NoiseModel
from wambat.sim.ready_start import NEUTRAL_POSE, ReadyStart
from wambat.sim.rest import REST_CANDIDATES, batting_poses, planner_probe, ready_pose
from wambat.sim.shapes import Circle, Polygon, Shape, distance, object_shape, place
from wambat.sim.targets import judge
from wambat.sim.throws import LaunchRanges, draw_throw
from wambat.sim.tracking import feedforward_time, swing_reference, switch_time

__all__ = ["REST_RULES", "EpisodeSettings", "arm_snapshot", "default_planner", "ready_pose",
           "run_episode"]

POST_STRIKE_WATCH = 0.3     # [s] a second touch is looked for this long after the strike
POST_FLIGHT = 2.5           # [s] post-impact flight integrated for the judgement
SEPARATION = 2e-3           # [m] gap after the strike that counts as separated
FLOOR = -1.1                # [m] below this, an unbatted object is gone
TRACKING_LIMIT = 0.01       # [rad] tracking error at the strike that is blamed for a miss
REPLAN_MARGIN = 0.01        # [s] no new cycle this close to the running plan's t*
READY_WINDOW = 0.4          # [s] the rest pose keeps clear of the flight until zone time + this
BATTING_X = 0.30            # [m] the batting line when the planner does not say its own
DEFAULT_BELIEF = 0.05       # relative σ of Table 2's e_d, e_m when the planner states none
# the arm's start: "ready" (`sim.ready_start`: the neutral pose, then a ready motion chosen from
# the estimate; nothing looks at the true flight), "neutral" (the neutral pose and no ready
# motion: the planner plans from rest there), "probe" (`sim.rest` with its planner probed on
# the TRUE state: an oracle), "nearest" (`sim.rest` on the true path, no planner asked)
REST_RULES = ("ready", "neutral", "probe", "nearest")


@dataclass(frozen=True)
class EpisodeSettings:
    """What one throw runs with (the campaign's choices)."""

    object_name: str = "pingpong"
    target_name: str = "board"
    camera_mode: str = "measurement"
    noise: NoiseModel = field(default_factory=NoiseModel)
    # [rad] candidate poses of the ready target (`sim.ready_start`) and of the oracle rest rules
    # (`sim.rest`: the clear one nearest the true path's batting poses)
    ready_poses: tuple[tuple[float, float], ...] = REST_CANDIDATES
    rest: str = "neutral"       # one of REST_RULES (probe, nearest: oracles on the true path)
    flight_time: float = 1.4                      # [s] longest incoming flight followed
    record_series: bool = True
    # "direct": the true arm in process tracks each plan; "link": the link's arm side in
    # process (`sim.link_backend.LocalArm`: the arm's checks, its follow-through), as
    # `wambat campaign` and `wambat bat` run by default
    arm: str = "direct"
    # [rad] the first plan starts the swing only when the predicted angle at its t* is known
    # to this σ (`sim.commit`; inf: off, every plan runs as Algorithm 1 says)
    commit_sigma: float = math.inf
    commit_deadline: float = 0.0   # [s] ... unless its t* is at most this far (`sim.commit`)
    # the estimator augmented with (e_d, e_m) (Section 9.1), its prior Table 2's values with the
    # planner's belief (`belief_e_d`, `belief_e_m`: relative σ), and the planner predicting
    # with the estimates (`Planner._adopt`); False: Table 2's values throughout
    online_coefficients: bool = False
    # when the centre d has no state (`NoPlan(NO_TASK)`), aim at d ± f x the target's
    # half-extent along the axis its judge reads (`wambat.planning.aim`); 0: the centre only
    aim_fraction: float = 0.0

    def __post_init__(self) -> None:
        if self.camera_mode not in CAMERA_MODES:
            raise InputError(f"camera_mode = {self.camera_mode!r} must be one of "
                             f"{', '.join(CAMERA_MODES)}")
        if self.rest not in REST_RULES:
            raise InputError(f"rest = {self.rest!r} must be one of {', '.join(REST_RULES)}")
        if self.arm not in ("direct", "link"):
            raise InputError(f"arm = {self.arm!r} must be 'direct' or 'link'")
        if not float(self.commit_sigma) > 0.0:
            raise InputError(f"commit_sigma = {self.commit_sigma!r} must be > 0 [rad] (inf: off)")
        if not float(self.commit_deadline) >= 0.0:
            raise InputError(f"commit_deadline = {self.commit_deadline!r} must be >= 0 [s]")
        if not 0.0 <= float(self.aim_fraction) <= 1.0:
            raise InputError(f"aim_fraction = {self.aim_fraction!r} must be in [0, 1] (0: off)")


def _radius(shape: Shape) -> float:
    r = 0.0
    for p in shape:
        if isinstance(p, Circle):
            r = max(r, float(np.hypot(*p.center)) + p.radius)
        else:
            assert isinstance(p, Polygon)
            r = max(r, float(np.max(np.hypot(p.vertices[:, 0], p.vertices[:, 1]))))
    return r


def default_planner(arm: Arm, obj: ObjectConfig, target_point: np.ndarray, **settings: Any):
    """`wambat.planning.Planner` for the object and the target point d (2,) [m]."""
    from wambat.planning import Planner, PlannerConfig, PlannerSettings

    config = PlannerConfig(arm=arm, obj=obj, target=np.asarray(target_point, dtype=float),
                           tau_p=load_camera().tau_p, settings=PlannerSettings(**settings))
    return Planner(config)


def arm_snapshot(t: float, ref: JointReference, running):
    """The commanded arm state at t for the planner (its `ArmState`, or a stand-in)."""
    try:
        from wambat.planning.types import ArmState
    except ImportError:  # pragma: no cover - the planner not installed: a duck-typed value
        from types import SimpleNamespace as ArmState  # type: ignore[assignment]
    return ArmState(t=t, angle=ref.angle.copy(), velocity=ref.velocity.copy(),
                    acceleration=ref.acceleration.copy(), running=running)


def _reference(t: float, running, hold: np.ndarray, limits) -> JointReference:
    """The controller's reference at t: `sim.tracking.swing_reference` (rest, swing, and the
    follow-through after t*)."""
    return swing_reference(t, running, hold, limits)


def _crossing_x(segment, x: float) -> list | None:
    t = np.arange(segment.start.t, segment.t_end, 1e-3)
    y = segment.states(t)
    d = y[:, 0] - x
    k = np.flatnonzero((d[:-1] < 0) & (d[1:] >= 0))
    if not k.size:
        return None
    i = int(k[0])
    f = -d[i] / (d[i + 1] - d[i])
    return (y[i, :2] + f * (y[i + 1, :2] - y[i, :2])).tolist()


def run_episode(settings: EpisodeSettings, seed: int, index: int, rng: np.random.Generator,
                arm: Arm, planner_factory: Callable[[Arm, ObjectConfig, np.ndarray], Any]
                = default_planner, arm_link: Callable[..., Any] | None = None) -> Episode:
    """Simulate throw `index` of the campaign `seed` with its generator `rng`.

    arm_link: None (the true arm in process, tracking each plan's trajectory), or
    `(arm, truth, rest) -> ` an arm behind the link (`wambat.sim.link_backend`: `LocalArm`,
    `RemoteArm`) with `SimulatedArm`'s stepping API, whose plan is the segments it accepted
    (`submit(trajectory)` -> a check with `ok`, `verdict`; `reference(t)`): each cycle's plan
    is streamed to it and a refused one counts as no plan (`ARM_<verdict>`); the planner
    starts from the arm's plan (`running`: the last trajectory it accepted, which it runs
    from that trajectory's t_a, before its arrival tick here).
    """
    if arm_link is None and settings.arm == "link":
        from wambat.sim.link_backend import LocalArm

        arm_link = LocalArm
    obj = load_object(settings.object_name)
    targets = load_experiments().targets
    if settings.target_name not in targets:
        raise InputError(f"target = {settings.target_name!r} must be one of {sorted(targets)}")
    target: Target = targets[settings.target_name]
    cam_cfg = load_camera()
    world_rng, throw_rng, camera_rng = (np.random.default_rng(s) for s in
                                        np.random.SeedSequence(rng.integers(2**63)).spawn(3))
    world = settings.noise.draw(world_rng, obj.e_d, obj.e_m, obj.restitution, obj.friction)
    target_x = float(throw_rng.uniform(*target.x_range))
    d = np.array([target_x, target.y])
    throw = draw_throw(throw_rng, index, world.e_d, world.e_m, world.spin_decay_time,
                       LaunchRanges.for_object(obj.name))
    shape, mass, sigma = object_shape(obj), obj.mass, obj.moment_of_inertia
    radius = _radius(shape)
    camera = SimCamera(settings.camera_mode, obj, camera_rng,
                       position_variance=world.position_variance, angle_sigma=world.angle_sigma,
                       latency=world.latency, camera_scale=world.camera_scale)
    planner = planner_factory(arm, obj, d)
    if settings.aim_fraction > 0.0:
        from wambat.planning.aim import AimingPlanner, aim_points

        planner = AimingPlanner(planner, [planner_factory(arm, obj, p) for p in
                                          aim_points(target, d, settings.aim_fraction)])
    planner_settings = getattr(getattr(planner, "config", None), "settings", None)
    estimator = _estimator(obj, settings.online_coefficients, planner_settings)
    batting_x = getattr(planner_settings, "batting_x", BATTING_X)
    starter = None
    if settings.rest in ("ready", "neutral"):
        rest = np.array(NEUTRAL_POSE, dtype=float)       # the same for every throw
    if settings.rest == "ready":
        if arm_link is not None:
            raise InputError("rest = 'ready' needs the arm in process: the link carries "
                             "planned swings only, not the ready motion")
        starter = ReadyStart(arm, obj, shape, planner_factory(arm, obj, d), batting_x,
                             settings.ready_poses)
    elif settings.rest in ("probe", "nearest"):   # the operator's rules on the true path
        batting = batting_poses(arm, obj, throw.flight, batting_x)
        probe = (planner_probe(planner_factory(arm, obj, d), throw.flight)
                 if settings.rest == "probe" else None)
        rest = ready_pose(arm, settings.ready_poses, throw.flight, shape,
                          min(throw.zone_time + READY_WINDOW, throw.flight.t_end), batting,
                          probe)
    tau_p = getattr(getattr(planner, "config", None), "tau_p", None)
    ready, ready_record = None, None
    linked = None if arm_link is None else arm_link(arm, world.arm, rest)
    sim = SimulatedArm(arm, world.arm, angle=rest) if linked is None else linked
    dt = sim.control_period
    frames = list(frame_times(camera_rng, cam_cfg.fps, world.jitter, settings.flight_time))
    segment = throw.flight
    hold = rest
    running, pending, last_plan = None, [], None
    plans, no_plans = 0, Counter[str]()
    strike, second, post, separated = None, None, None, False
    strike_tracking = None
    saturated, max_err = 0, 0.0
    ticks, f_rows = [], []
    t = 0.0

    def reference(t: float) -> JointReference:
        if linked is not None:
            return linked.reference(t)
        if running is None and ready is not None:
            return ready.at(t)
        return _reference(t, running, hold, arm.limits)

    while t < settings.flight_time + POST_STRIKE_WATCH:
        while frames and frames[0] <= t + dt and strike is None:
            tk = frames.pop(0)
            obs = camera.observe(segment.state(tk))
            est = estimator.update(tk, obs.position, obs.angle)
            f_rows.append((tk, segment.state(tk).position, est.position, est.velocity))
            basis = running if linked is None else linked.running  # the arm's plan at t_a
            if basis is not None and tk + camera.latency > basis.t_end - REPLAN_MARGIN:
                continue
            if starter is not None and ready_record is None and getattr(est, "converged",
                                                                        False):
                goal = starter.target(est, hold)
                ready = starter.motion(obs.arrival, hold, goal)
                ready_record = {"decided_at": float(tk), "target": goal.tolist(),
                                "start": None if ready is None else ready.t_start,
                                "end": None if ready is None else ready.t_end}
            if basis is None and ready is not None and tau_p is not None:
                t_a = tk + tau_p      # the planner's own t_a: the swing starts from the
                result = planner.plan(est, arm_snapshot(t_a, ready.at(t_a), None), tk)  # ready
            else:
                result = planner.plan(est, arm_snapshot(tk, reference(tk), basis), tk)
            if (basis is None and math.isfinite(settings.commit_sigma)
                    and getattr(result, "found", False) and not may_commit(
                        est, result.t_star - tk, settings.commit_sigma, obj.shape != "ball",
                        settings.commit_deadline)):
                no_plans["UNSURE_ANGLE"] += 1     # held back: the swing waits (sim.commit)
                continue
            check = (None if linked is None or not getattr(result, "found", False)
                     else linked.submit(result.trajectory))
            if check is not None and not check.ok:
                no_plans[f"ARM_{check.verdict.name}"] += 1
            elif getattr(result, "found", False):
                plans += 1
                pending.append((switch_time(obs.arrival, result.trajectory), result))
            else:
                reason = getattr(result, "reason", "no plan")
                no_plans[getattr(reason, "name", str(reason))] += 1
        while pending and pending[0][0] <= t:
            _, last_plan = pending.pop(0)
            running = last_plan.trajectory
        ref = reference(t)
        phi0, w0 = sim.angle.copy(), sim.velocity.copy()
        st = sim.step(ref, reference(feedforward_time(t, dt, running)))
        if strike is None:
            saturated += int(np.any(st.saturated)) if running is not None else 0
            max_err = max(max_err, float(np.max(np.abs(st.tracking_error))))
        ticks.append((t, phi0, w0, ref.angle, ref.velocity, st.torque))
        motion = ArmMotion(t, t + dt, phi0, w0, st.angle, st.velocity)
        flight_now = segment if post is None else post
        if strike is not None and not separated:
            o = flight_now.state(min(t + dt, flight_now.t_end))
            gap = distance(bat_shape(arm, st.angle), place(shape, o.position, o.angle)).gap
            separated = gap > SEPARATION
        elif t + dt <= flight_now.t_end:
            hit = first_contact(arm, motion, flight_now, shape, radius)
            if hit is not None and strike is None:
                t_c, contact, o = hit
                phi_c, w_c = sim.state_within_tick(t_c)
                strike = resolve_strike(arm, sim.mass_matrix(phi_c), phi_c, w_c, contact, o,
                                        mass, sigma, world.restitution, world.friction)
                sim.jump_within_tick(t_c, strike.arm_velocity_jump)
                planned = reference(t_c)
                strike_tracking = {"planned_angle": planned.angle.tolist(),
                                   "planned_velocity": planned.velocity.tolist(),
                                   "actual_angle": phi_c.tolist(),
                                   "actual_velocity": w_c.tolist()}
                post = fly(strike.object_after, POST_FLIGHT, world.e_d, world.e_m,
                           world.spin_decay_time)
            elif hit is not None:
                second = hit[0]
                break
        t += dt
        if strike is not None and t > strike.time + POST_STRIKE_WATCH:
            break
        if strike is None and flight_now.state(min(t, flight_now.t_end)).position[1] < FLOOR:
            break
    judgement = None if post is None else judge(target, target_x, post, shape, radius)
    err = 0.0 if strike_tracking is None else float(np.max(np.abs(
        np.subtract(strike_tracking["planned_angle"], strike_tracking["actual_angle"]))))
    failure = _failure(plans, no_plans, strike, second, judgement, saturated, err)
    series = None
    if settings.record_series:
        series = _series(ticks, f_rows)
    return Episode(
        seed=seed, index=index,
        object={"name": obj.name, "mass": mass, "moment_of_inertia": sigma},
        target={"kind": target.kind, "name": target.name, "position": d.tolist()},
        true_coefficients=world.record(), judgement=judgement, failure=failure, strike=strike,
        second_contact=second,
        planned_crossing=None if last_plan is None else np.asarray(
            last_plan.predicted_crossing).tolist(),
        simulated_crossing=None if post is None else _crossing_x(post, target_x),
        plans=plans, no_plans=dict(no_plans), saturated_ticks=saturated,
        max_tracking_error=max_err, redraws=throw.redraws, camera_mode=settings.camera_mode,
        strike_tracking=strike_tracking, series=series,
        rest={"rule": settings.rest, "pose": np.asarray(rest, float).tolist(),
              "ready": ready_record}, last_plan=plan_record(last_plan))


def _estimator(obj: ObjectConfig, online: bool, planner_settings: Any):
    """The hybrid estimator of the closed loop: Table 2's e_d, e_m, or (online) them estimated
    with the prior N(Table 2's, (belief × Table 2's)²) each, the planner's belief (relative σ
    `belief_e_d`, `belief_e_m`; 0.05 when the planner does not state one), never the world's."""
    from wambat.estimation import HybridEstimator, HybridSettings

    if not online:
        return HybridEstimator(HybridSettings.from_config(obj.name))
    rel_d = float(getattr(planner_settings, "belief_e_d", DEFAULT_BELIEF))
    rel_m = float(getattr(planner_settings, "belief_e_m", DEFAULT_BELIEF))
    prior = (obj.e_d, rel_d * abs(obj.e_d), obj.e_m, rel_m * abs(obj.e_m))
    return HybridEstimator(HybridSettings.from_config(
        obj.name, estimate_coefficients=True, coefficient_prior=prior))


def _failure(plans, no_plans, strike, second, judgement, saturated, err) -> Failure | None:
    if strike is not None and plans == 0:  # the object flew into the bat at rest, never planned
        return Failure.NO_FEASIBLE_STATE   # for (a second touch after it is not the cause)
    if second is not None:
        return Failure.SECOND_CONTACT
    if strike is None:
        if plans == 0:
            late = no_plans and set(no_plans) <= {"T_STAR_PAST"}
            return Failure.PLAN_TOO_LATE if late else Failure.NO_FEASIBLE_STATE
        if saturated:
            return Failure.TORQUE_SATURATION
        return Failure.MISSED_CONTACT
    if judgement is not None and judgement.success:
        return None
    if err > TRACKING_LIMIT:
        return Failure.TRACKING_ERROR
    if saturated:
        return Failure.TORQUE_SATURATION
    return Failure.PREDICTION_ERROR


def _series(ticks: list, f_rows: list) -> EpisodeSeries:
    nan2 = np.full((0, 2), math.nan)
    arr = (lambda i: np.array([r[i] for r in ticks], dtype=float)) if ticks else None
    farr = (lambda i: np.array([r[i] for r in f_rows], dtype=float)) if f_rows else None
    return EpisodeSeries(
        tick_t=arr(0) if arr else np.zeros(0), arm_angle=arr(1) if arr else nan2,
        arm_velocity=arr(2) if arr else nan2, ref_angle=arr(3) if arr else nan2,
        ref_velocity=arr(4) if arr else nan2, torque=arr(5) if arr else nan2,
        frame_t=farr(0) if farr else np.zeros(0),
        object_position=farr(1) if farr else nan2,
        estimate_position=farr(2) if farr else nan2, estimate_velocity=farr(3) if farr else nan2)
