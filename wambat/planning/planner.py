"""One replanning cycle of Algorithm 1 (Section 7): `Planner(config).plan(estimate, arm, t0)`.

Per camera frame: the estimate at t0 is checked (finite, converged: line 6); the batting time
t* is initialised (the running plan's t*, else when the object is predicted to reach
`batting_x`: line 7) and tried as t*, t* + δt, t* − δt, t* + 2δt, … (lines 8-15): at each, the
object's centre, velocity, rotation and spin are predicted (lines 9-10; rotation at constant
spin), the feasible poses found (Section 4) and Ξ searched (Section 6, paper or region mode).
The search ends at the first t* with a state, or when the object is beyond the arm's reach at
two consecutive t*. The new joint trajectories (59) start at t_a = t0 + τ_p from the running
ones' state there (continuous in angle, velocity, acceleration: line 18). Without a state the
cycle returns `NoPlan` and the caller keeps the running trajectories (line 20). A bad input
(NaN, not converged, a t* in the past, the object out of reach) is a `NoPlan` with its reason.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from wambat.config import GRAVITY, JointLimits, ObjectConfig
from wambat.errors import InputError
from wambat.model.arm import Arm
from wambat.model.flight.spin_decay import decayed_rotation, mean_spin
from wambat.planning import flight_kernel
from wambat.planning.boundary import Boundary, boundary_of, contact_samples
from wambat.planning.kernels import kernel
from wambat.planning.poses import feasible_poses, joint_ranges, scan_window
from wambat.planning.reuse import TableReuse
from wambat.planning.robust import estimate_uncertainty
from wambat.planning.search import Region, paper_search, region_search
from wambat.planning.second_contact import Screen, spread_choices
from wambat.planning.settings import PlannerSettings
from wambat.planning.space_memo import SpaceMemo
from wambat.planning.states import StateSpace
from wambat.planning.stopping import StopLimits, check_stop, stoppable_choice, stoppable_space
from wambat.planning.types import (
    ArmState,
    ArmTrajectory,
    NoPlan,
    ObjectState,
    Plan,
    PredictedObject,
    Reason,
)
from wambat.prediction import get_predictor
from wambat.prediction.predictors import MAX_HORIZON
from wambat.trajectory import StartState, Terminal, make_generator
from wambat.trajectory.follow_through import magnitudes
from wambat.trajectory.quartic import (
    QuarticGenerator,
    QuarticTrajectory,
    check_one,
    coefficients,
)

__all__ = ["Planner", "PlannerConfig", "SEARCHES"]

SEARCHES = {"paper": paper_search, "region": region_search}
MAX_SPEED = 50.0      # [m/s] above any thrown object's speed: an estimate this fast is junk
MAX_SPIN = 2000.0     # [rad/s] likewise for the spin
MAX_DECAY = 50.0      # [1/s] the spin's decay rate λ: air damps these bodies at ~0.1 1/s
MAX_MISS = 1e-3       # [m] a plan's crossing of d under the predictor, checked before return
T_STAR_SAMPLES = 401  # times of the incoming flight where line 7's t* is looked for
# the online e_d, e_m (a state's, `ObjectState.e_d`) are adopted when either moves by more than
# this fraction of its Table 2 value from the ones in use; adopting drops the kept task tables
COEFFICIENT_STEP = 0.005
# an online e_d or e_m further than this fraction of its Table 2 value from it (ten σ of the
# planner's 5 % belief) is junk: the estimate that carries it is refused as implausible
MAX_COEFFICIENT_CHANGE = 0.5
# how far a cycle got, to report the constraint that emptied Ξ (later = more informative)
_PROGRESS = [Reason.T_STAR_PAST, Reason.OUT_OF_REACH, Reason.NO_POSE, Reason.NO_OMEGA2,
             Reason.NO_OMEGA1, Reason.NO_TASK, Reason.NO_TRAJECTORY, Reason.NO_STOP,
             Reason.SECOND_CONTACT]
# a chosen state's own failures, after which region mode tries the region's other states
_CHOICE_REASONS = (Reason.NO_TRAJECTORY, Reason.NO_STOP)


@dataclass(frozen=True, eq=False)
class PlannerConfig:
    """What a planner is built from: the arm, the object, the target d, τ_p and the settings."""

    arm: Arm
    obj: ObjectConfig
    target: np.ndarray            # d (2,) [m]
    tau_p: float                  # [s] image to trajectory switch (Appendix G)
    settings: PlannerSettings = PlannerSettings()

    @classmethod
    def load(cls, object_name: str = "pingpong", target: str | None = None,
             target_x: float | None = None, settings: PlannerSettings | None = None,
             arm: Arm | None = None) -> PlannerConfig:
        """From the configuration files: `target` names an experiment's target (default: the
        first one batted with this object), `target_x` its x (default: the middle of its range)."""
        from wambat.config import load_camera, load_experiments, load_object
        from wambat.model.arm import load_arm

        obj = load_object(object_name)
        targets = load_experiments().targets
        if target is None:
            target = next(n for n, t in targets.items() if t.object == object_name)
        if target not in targets:
            raise InputError(f"target = {target!r} must be one of {sorted(targets)}")
        tgt = targets[target]
        x = 0.5 * sum(tgt.x_range) if target_x is None else float(target_x)
        if not math.isfinite(x):
            raise InputError(f"target_x = {target_x!r} must be finite")
        return cls(arm=arm or load_arm(), obj=obj, target=np.array([x, tgt.y]),
                   tau_p=load_camera().tau_p,
                   settings=settings or PlannerSettings.from_file())


class Planner:
    """Algorithm 1's planning step; one instance per flight (it holds no flight state but
    the task tables it may reuse in the next cycle, `reuse.TableReuse`)."""

    def __init__(self, config: PlannerConfig):
        self.config = config
        s = config.settings
        self.generator = make_generator(s.generator)
        self.predictor = get_predictor(s.incoming_predictor)
        self.boundary: Boundary = boundary_of(config.obj.shape, config.obj.geometry)
        self.ranges = joint_ranges(config.arm, s.limits)
        self.limits: tuple[JointLimits, JointLimits] = tuple(  # type: ignore[assignment]
            replace(config.arm.limits[k], angle=self.ranges[k]) for k in range(2))
        g = config.obj.geometry
        self.size = 0.5 * max(g.get("diameter", 0.0), g.get("edge", 0.0) * math.sqrt(2),
                              2 * g.get("rod_length", 0.0) + 2 * g.get("ball_diameter", 0.0))
        a = config.arm
        self.reach = a.l1 + a.l2 + a.l_b + self.size
        # task tables kept between this flight's cycles (None: every cycle builds its own)
        self.tables = TableReuse(s.reuse_shift) if s.reuse_shift > 0.0 else None
        # the incoming flight by the compiled RK4 directly (`predict`)
        self._direct_rk4 = s.incoming_predictor == "rk4" and flight_kernel.available()
        self.stop_limits = StopLimits.of(config.arm)   # the arm's stop constraint (stopping.py)
        self.memo = SpaceMemo()   # impulse tables kept for equal inputs (space_memo.py)
        self.second_contact = Screen.of(config)   # None when off (second_contact.py)
        # the chosen state's checks in one compiled call (`_plan_from`): their limits as arrays
        self._chosen = kernel("chosen_numba")
        self._fast_checks = (isinstance(self.generator, QuarticGenerator)
                             and not s.torque_check and self._chosen is not None)
        self._plan_limits = _limits_array(self.limits)
        self._stop_limits = _limits_array(self.stop_limits.joints)
        self._stop_ranges = np.array(self.stop_limits.ranges, dtype=float)
        self._stop_magnitudes = np.array([magnitudes(lim) for lim in self.stop_limits.joints])
        self._quartic_tol = float(getattr(self.generator, "tol", 0.0))
        # line 7's first t*: the incoming flight's samples, compiled for "rk4"
        self._t_samples = np.linspace(0.0, s.task_horizon, T_STAR_SAMPLES)
        self._t_star_kernel = kernel("t_star_numba") if self._direct_rk4 else None
        self.table2 = config.obj   # the configured object: Table 2's e_d, e_m
        self.coefficient_updates = 0   # times online coefficients were adopted (`_adopt`)

    def _online_coefficients(self, state: ObjectState) -> tuple[float, float] | str | None:
        """The state's online (e_d, e_m); None when it carries none (NaN: the estimate used
        Table 2's); a reason [str] when they are not numbers, not finite, or further than
        MAX_COEFFICIENT_CHANGE × Table 2's from Table 2's. Never raises."""
        try:
            e_d, e_m = float(state.e_d), float(state.e_m)
        except (TypeError, ValueError):
            return f"online coefficients e_d = {state.e_d!r}, e_m = {state.e_m!r} are not numbers"
        if math.isnan(e_d) and math.isnan(e_m):
            return None
        t2 = self.table2
        if not (abs(e_d - t2.e_d) <= MAX_COEFFICIENT_CHANGE * t2.e_d
                and abs(e_m - t2.e_m) <= MAX_COEFFICIENT_CHANGE * abs(t2.e_m)):
            return (f"online coefficients e_d = {e_d:.4g}, e_m = {e_m:.4g} beyond "
                    f"{MAX_COEFFICIENT_CHANGE:g} × Table 2's ({t2.e_d:.4g}, {t2.e_m:.4g}) from it")
        return e_d, e_m

    def _adopt(self, coefficients: tuple[float, float] | None) -> None:
        """Predict with the state's online (e_d, e_m) (eq. (35), Section 9.1) from now on when
        they moved by more than COEFFICIENT_STEP × Table 2's from the ones in use, and with
        Table 2's again when a state carries none (its estimate used Table 2's): the config's
        object gets them (so `predict`, `initial_t_star`, the task table, the strike's flight,
        the robust choice and the second-contact screen all use them) and the task tables kept
        between cycles, built on the old ones, are dropped."""
        o, t2 = self.config.obj, self.table2
        if coefficients is None:
            if o is t2:
                return
            obj = t2
        else:
            e_d, e_m = coefficients
            if (abs(e_d - o.e_d) <= COEFFICIENT_STEP * t2.e_d
                    and abs(e_m - o.e_m) <= COEFFICIENT_STEP * abs(t2.e_m)):
                return
            obj = replace(o, e_d=e_d, e_m=e_m)
        self.config = replace(self.config, obj=obj)
        self.second_contact = Screen.of(self.config)
        s = self.config.settings
        self.tables = TableReuse(s.reuse_shift) if s.reuse_shift > 0.0 else None
        self.coefficient_updates += 1

    # ------------------------------------------------------------------ prediction
    def predict(self, state: ObjectState, t_star: float) -> PredictedObject:
        """The object at t* (Algorithm 1 lines 9-10), from its state at state.t ≤ t*. The
        "rk4" predictor by `flight_kernel.predict_one` (its numbers, without the checks the
        cycle's entry made) for a horizon in [0, MAX_HORIZON]. θ_o, ω_o at t* under the
        state's spin decay λ (`spin_decay.decayed_rotation`; λ = 0: line 10's θ_o + ω_o Δt);
        the Magnus term's spin decays along the compiled flight (`predict_decaying`), and is
        the mean spin over [state.t, t*] for the other predictors (which hold it constant)."""
        o, s = self.config.obj, self.config.settings
        dt = t_star - state.t
        rate = state.decay_rate
        theta, omega = decayed_rotation(state.theta, state.omega, rate, dt)
        # read only by region mode's robust choice (`robust.uncertainty_matrix`)
        uncertainty = (estimate_uncertainty(state, dt, rate)
                       if s.mode == "region" and s.region_choice == "robust" else None)
        if self._direct_rk4 and 0.0 <= dt <= MAX_HORIZON:
            if rate == 0.0:
                p1, v1 = flight_kernel.predict_one(state.position, state.velocity, state.omega,
                                                   o.e_d, o.e_m, dt)
            else:
                p1, v1 = flight_kernel.predict_decaying(state.position, state.velocity,
                                                        state.omega, rate, o.e_d, o.e_m, dt)
            return PredictedObject(t=float(t_star), position=p1, velocity=v1,
                                   theta=theta, omega=omega,
                                   uncertainty=uncertainty)
        spin = mean_spin(state.omega, rate, dt)
        p, v = self.predictor.predict(state.position, state.velocity, spin, o.e_d, o.e_m,
                                      np.array([t_star - state.t]))
        return PredictedObject(t=float(t_star), position=p[0], velocity=v[0],
                               theta=theta, omega=omega,
                               uncertainty=uncertainty)

    def initial_t_star(self, state: ObjectState, arm: ArmState, t_a: float,
                       compiled: bool = True) -> float | None:
        """Line 7: the running plan's t*, else when the object reaches x = batting_x (−inf
        when it has passed that line already, None when it never reaches it): the first
        sign change of x − batting_x over `T_STAR_SAMPLES` times of the incoming predictor,
        interpolated linearly. For "rk4" the samples in one compiled call
        (`t_star_numba.first_reach`, the predictor's numbers; compiled=False: the predictor)."""
        if arm.running is not None and arm.running.t_end > t_a:
            return float(arm.running.t_end)
        o, s = self.config.obj, self.config.settings
        t = self._t_samples
        if compiled and self._t_star_kernel is not None:
            status, i, d0, d1 = self._t_star_kernel.first_reach(
                state.position, state.velocity, state.omega, o.e_d, o.e_m, GRAVITY, t,
                s.batting_x)
            if status:     # 1 never reached, 2 not finite, 3 past the line and moving away
                return (None, math.nan, -math.inf)[status - 1]
            return float(state.t + t[i] + (t[i + 1] - t[i]) * d0 / (d0 - d1))
        p, _ = self.predictor.predict(state.position, state.velocity, state.omega, o.e_d,
                                      o.e_m, t)
        if not np.all(np.isfinite(p)):
            return math.nan
        dx = p[:, 0] - s.batting_x
        if dx[0] <= 0.0 and dx[1] < dx[0]:
            return -math.inf     # already past the batting line, moving away from it: t* < t0
        cross = np.nonzero(np.sign(dx[:-1]) != np.sign(dx[1:]))[0]
        if cross.size == 0:
            return None
        i = int(cross[0])
        return float(state.t + t[i] + (t[i + 1] - t[i]) * dx[i] / (dx[i] - dx[i + 1]))

    # ------------------------------------------------------------------ one cycle
    def plan(self, estimate: Any, arm_state: ArmState, t0: float) -> Plan | NoPlan:
        """Plan the batting state and trajectories from the estimate at t0 (never raises on a
        bad estimate: see `Reason`)."""
        try:
            state = estimate if isinstance(estimate, ObjectState) else \
                ObjectState.from_estimate(estimate)
        except (AttributeError, TypeError, ValueError) as err:
            return NoPlan(t0, Reason.NON_FINITE_ESTIMATE, f"unusable estimate: {err}")
        if self.config.obj.shape == "ball":
            state = state.without_rotation()
        if not (state.is_finite() and math.isfinite(t0)):
            return NoPlan(t0, Reason.NON_FINITE_ESTIMATE, f"estimate at t = {state.t}")
        if float(np.hypot(*state.velocity)) > MAX_SPEED or abs(state.omega) > MAX_SPIN:
            return NoPlan(t0, Reason.IMPLAUSIBLE_ESTIMATE,
                          f"speed {float(np.hypot(*state.velocity)):.3g} m/s, spin "
                          f"{state.omega:.3g} rad/s (limits {MAX_SPEED}, {MAX_SPIN})")
        if not 0.0 <= state.decay_rate <= MAX_DECAY:   # a negative λ is a spin that grows
            return NoPlan(t0, Reason.IMPLAUSIBLE_ESTIMATE, f"spin decay rate "
                          f"{state.decay_rate:.3g} 1/s outside [0, {MAX_DECAY}]")
        if not state.converged:
            return NoPlan(t0, Reason.NOT_CONVERGED)
        coefficients = self._online_coefficients(state)
        if isinstance(coefficients, str):
            return NoPlan(t0, Reason.IMPLAUSIBLE_ESTIMATE, coefficients)
        self._adopt(coefficients)
        t_a = t0 + self.config.tau_p
        start = self._start(arm_state, t_a)
        if start is None:
            return NoPlan(t0, Reason.BAD_ARM_STATE, f"arm state {arm_state.angle!r} at t_a")
        with np.errstate(all="ignore"):
            t_init = self.initial_t_star(state, arm_state, t_a)
        if t_init is not None and math.isnan(t_init):
            return NoPlan(t0, Reason.NON_FINITE_ESTIMATE, "the predicted flight is not finite")
        if t_init is None:
            return NoPlan(t0, Reason.OUT_OF_REACH,
                          f"the object never reaches x = {self.config.settings.batting_x} m")
        if t_init < t_a:
            return NoPlan(t0, Reason.T_STAR_PAST, "the object has passed x = batting_x")
        return self._search(state, start, t0, t_a, t_init)

    def _joint_plan(self, start: StartState, terminal: Terminal, tau: float,
                    limits: JointLimits):
        """The generator's trajectory of one joint to its batting state (the quartic's by
        its scalar check, `_quartic_one`)."""
        if isinstance(self.generator, QuarticGenerator):
            return _quartic_one(self.generator, start, terminal, tau, limits)
        return self.generator.plan(start, terminal, tau, limits)

    def _start(self, arm: ArmState, t_a: float) -> tuple[StartState, StartState] | None:
        if not (arm.is_finite() and math.isfinite(arm.t)) or t_a < arm.t:
            return None
        q, qd, qdd = arm.at(t_a)
        for k, lim in enumerate(self.limits):
            for x, rng in ((q[k], lim.angle), (qd[k], lim.velocity), (qdd[k], lim.acceleration)):
                if not (rng[0] <= x <= rng[1]):
                    return None
        return tuple(StartState(angle=float(q[k]), velocity=float(qd[k]),
                                acceleration=float(qdd[k])) for k in range(2))  # type: ignore

    def _search(self, state: ObjectState, start, t0: float, t_a: float,
                t_init: float) -> Plan | NoPlan:
        s = self.config.settings
        worst, detail, out_of_reach, tries = Reason.T_STAR_PAST, "", 0, 0
        for i in range(s.max_tries):
            k = (i + 1) // 2
            t_star = t_init + (k if i % 2 else -k) * s.delta_t   # t*, t*+δt, t*−δt, …
            tries += 1
            if t_star - t_a < s.min_swing:
                continue
            pred = self.predict(state, t_star)
            if not (np.all(np.isfinite(pred.position)) and np.all(np.isfinite(pred.velocity))):
                return NoPlan(t0, Reason.NON_FINITE_ESTIMATE, "prediction is not finite", tries)
            if float(np.hypot(*pred.position)) > self.reach:
                out_of_reach += 1
                worst = max(worst, Reason.OUT_OF_REACH, key=_PROGRESS.index)
                if out_of_reach >= 2:
                    break
                continue
            out_of_reach = 0
            result = self.plan_at(pred, start, t0, t_a)
            if isinstance(result, Plan):
                return replace(result, tries=tries)
            if _PROGRESS.index(result.reason) >= _PROGRESS.index(worst):
                worst, detail = result.reason, result.detail
        return NoPlan(t0, worst, detail, tries)

    def space_at(self, pred: PredictedObject, start, t_a: float) -> StateSpace | NoPlan:
        """The state space at t* = pred.t (poses, reachable sets), or why it is empty."""
        c = self.config
        geometry, scan = c.obj.geometry, c.settings.scan_samples
        window = scan_window(c.arm, self.boundary, geometry, scan, pred.position, pred.theta,
                             self.ranges)
        if window is not None:  # resample the feasible stretch of normals at the resolution
            samples = contact_samples if self.memo is None else self.memo.contact_samples
            poses = feasible_poses(c.arm, samples(
                self.boundary, geometry, c.settings.contact_samples, pred.position,
                pred.theta, window=window), self.ranges)
        else:
            poses = None
        if poses is None or poses.count == 0:
            return NoPlan(t_a, Reason.NO_POSE, f"t* = {pred.t:.4f} s")
        return StateSpace.build(c.arm, c.obj, c.settings, self.generator, c.target, pred,
                                poses, start, pred.t - t_a, self.limits, self.tables,
                                memo=self.memo)

    def plan_at(self, pred: PredictedObject, start, t0: float, t_a: float) -> Plan | NoPlan:
        """Search Ξ at one t* and build the plan (Section 6 and line 17)."""
        space = self.space_at(pred, start, t_a)
        if isinstance(space, NoPlan):
            return replace(space, t0=t0)
        # step 1 leaves no ω2 at any pose: the search's own answer, without its tables
        if bool(np.all(space.reach2.is_empty())):
            return NoPlan(t0, Reason.NO_OMEGA2, f"t* = {pred.t:.4f} s", 0)
        space, kept = stoppable_space(space, self.stop_limits)   # stopping.py: stoppable ω2 only
        if not kept:
            return NoPlan(t0, Reason.NO_STOP, f"t* = {pred.t:.4f} s: no reachable ω2 J2 "
                          "can stop from within its velocity and acceleration limits")
        region = SEARCHES[self.config.settings.mode](space)
        if region.choice is None:
            return NoPlan(t0, _empty_reason(region), f"t* = {pred.t:.4f} s", 0)
        return self._screened(space, region, t0, t_a)

    def _screened(self, space: StateSpace, region: Region, t0: float,
                  t_a: float) -> Plan | NoPlan:
        """`_plan_from`, in region mode the region's other states when the choice fails its
        own checks (`_alternates`), the plan checked for a second contact in the planner's own
        model (`second_contact.Screen.first_clear`: the next states of the region when it
        fails; none clears: `Reason.SECOND_CONTACT`)."""
        plan = self._plan_from(space, region, t0, t_a)
        if isinstance(plan, NoPlan) and plan.reason in _CHOICE_REASONS:
            plan = self._alternates(space, region, plan, t0, t_a)
        if self.second_contact is None or not isinstance(plan, Plan):
            return plan
        clear, checks = self.second_contact.first_clear(
            plan, space, region, lambda other: self._plan_from(space, other, t0, t_a))
        if clear is None:
            return NoPlan(t0, Reason.SECOND_CONTACT, f"t* = {space.predicted.t:.4f} s: "
                          f"{len(checks)} states touch the object again after the strike")
        return clear

    def _alternates(self, space: StateSpace, region: Region, failed: NoPlan, t0: float,
                    t_a: float) -> Plan | NoPlan:
        """Region mode, when the choice fails a check of its own (`failed`: its trajectory's
        or its stop's, `_CHOICE_REASONS`, which the region's cells are not filtered by): up to
        `choice_alternates` other found states of the region spread over it
        (`second_contact.spread_choices`), each through the same `_plan_from`; the first plan,
        else `failed` (its detail counting the states tried). Paper mode keeps (65)'s choice
        alone. The order is `spread_choices`': the nearest other found cell first (on the
        bench's whole flights it is the one that passes in 25 of 27 cycles rescued), then
        evenly spaced ranks out to the farthest, so a failure that covers the choice's
        neighbourhood still meets states elsewhere in Ξ (docs/planner.md)."""
        s, ch = self.config.settings, region.choice
        if s.mode != "region" or s.choice_alternates <= 0 or ch is None:
            return failed
        others = spread_choices(space, region, float(space.poses.phi[ch.pose, 0]), ch.omega2,
                                s.choice_alternates)
        for choice in others:
            plan = self._plan_from(space, replace(region, choice=choice), t0, t_a)
            if isinstance(plan, Plan):
                return plan
        return replace(failed, detail=f"{failed.detail} (and {len(others)} other states of "
                       "the region)")

    def _plan_from(self, space: StateSpace, region: Region, t0: float,
                   t_a: float) -> Plan | NoPlan:
        """The chosen state's checks and the plan (line 17): the stop constraint's choice
        (`stoppable_choice`), the trajectories' check, the torques when enabled, the stop
        from the swing's end and its jerk (`check_stop`), the crossing of d under the
        predictor. For the quartic generator the checks first run as one compiled call
        (`chosen_numba.verdict`); when it passes every one, the trajectories are built
        without their checks, else the Python checks below decide and word the reason."""
        ch = region.choice
        if ch is not None and self._fast_checks:
            stage, coef = self._verdict(space, ch.pose, ch.omega1, ch.omega2)
            if stage == 0:
                return self._plan_of(space, region, ch, t0, t_a, self._quartics(space, coef))
        ch = stoppable_choice(space, region, self.stop_limits)   # stopping.py
        if ch is None:
            return NoPlan(t0, Reason.NO_STOP, "no state of the region can stop within the limits")
        P = space.poses
        phi, omega = P.phi[ch.pose], np.array([ch.omega1, ch.omega2])
        joints = []
        for k in range(2):
            traj = self._joint_plan(space.start[k], Terminal(float(phi[k]), float(omega[k])),
                                    space.tau, self.limits[k])
            if not bool(np.all(traj.ok)):
                return NoPlan(t0, Reason.NO_TRAJECTORY, f"joint {k + 1}: {traj.reason!r}")
            joints.append(traj)
        if self.config.settings.torque_check:
            from wambat.trajectory.torque import check_torque

            torque = check_torque(self.config.arm, joints, duration=space.tau)
            if not bool(torque.ok):
                return NoPlan(t0, Reason.NO_TRAJECTORY,
                              f"peak torques {np.round(torque.peak, 2).tolist()} N·m exceed "
                              "the limits")
        stop = check_stop(self.stop_limits, joints, space.tau)   # stopping.py
        if not stop.ok:
            return NoPlan(t0, stop.reason, stop.detail)
        return self._plan_of(space, region, ch, t0, t_a, (joints[0], joints[1]))

    def _plan_of(self, space: StateSpace, region: Region, ch, t0: float, t_a: float,
                 joints: tuple) -> Plan | NoPlan:
        """The plan of a checked state `ch` (a `search.Choice`) with its trajectories, once
        its crossing of d under the predictor is within `MAX_MISS`."""
        P, p = space.poses, ch.pose
        omega = np.array([ch.omega1, ch.omega2])
        hit = space.strike_one(p, omega)                       # the predictor itself
        miss = float(hit.crossing[0, 1] - space.target[1])
        if not abs(miss) <= MAX_MISS:
            return NoPlan(t0, Reason.NO_TASK, f"the chosen state's crossing misses d by "
                          f"{miss!r} m under the predictor")
        return Plan(
            t0=t0, t_star=space.predicted.t, phi=P.phi[p].copy(), omega=omega,
            side=int(P.side[p]), contact_offset=float(P.a[p]), contact_point=P.c[p].copy(),
            normal=P.n[p].copy(), contact_angle=float(P.s[p]),
            object_at_t_star=space.predicted, velocity_after=hit.v_after[0],
            spin_after=float(hit.spin_after[0]), target=space.target.copy(),
            predicted_crossing=hit.crossing[0], crossing_time=float(hit.t_cross[0]),
            trajectory=ArmTrajectory(t_a, space.predicted.t, joints,
                                     self.config.settings.generator),
            mode=region.mode, region_area=region.area, tries=1)

    def _verdict(self, space: StateSpace, pose: int, omega1: float,
                 omega2: float) -> tuple[int, np.ndarray]:
        """`chosen_numba.verdict` of the state (pose, ω1, ω2) of `space`: the first stage of
        `_plan_from`'s checks that fails (0 when all pass), the quartics' coefficients."""
        assert self._chosen is not None   # `_fast_checks` holds only with the kernel
        s0, s1 = space.start
        start = np.array([[s0.angle, s0.velocity, s0.acceleration],
                          [s1.angle, s1.velocity, s1.acceleration]], dtype=float)
        return self._chosen.verdict(start, space.poses.phi[pose], np.array([omega1, omega2]),
                                   space.tau, self._plan_limits, self._stop_limits,
                                   self._stop_ranges, self._stop_magnitudes, self._quartic_tol)

    def _quartics(self, space: StateSpace, coef: np.ndarray) -> tuple:
        """Both joints' quartics (59) of a state `_verdict` passed (ok, no flags) from its
        coefficients (2, 5)."""
        return tuple(QuarticTrajectory(coef[k], space.tau, np.array(True),
                                       np.array(0, dtype=np.int64)) for k in range(2))


def _quartic_one(generator: QuarticGenerator, start: StartState, terminal: Terminal,
                 tau: float, limits: JointLimits) -> QuarticTrajectory:
    """`generator.plan` for one joint's one state: the quartic (59) with its exact check
    (60)-(64) in plain floats (`check_one`, tested equal to the vectorized check; the cycle
    has validated the start state, τ and the terminal state already)."""
    reason = check_one(float(start.angle), float(start.velocity), float(start.acceleration),
                       float(terminal.angle), float(terminal.velocity), float(tau), limits,
                       generator.tol)
    return QuarticTrajectory(coefficients(start, terminal, float(tau)), float(tau),
                             np.array(reason == 0), np.array(reason, dtype=np.int64))


def _limits_array(limits) -> np.ndarray:
    """(2, 4, 2) angle, velocity, acceleration, jerk ranges of two `JointLimits`."""
    return np.array([[lim.angle, lim.velocity, lim.acceleration, lim.jerk] for lim in limits],
                    dtype=float)


def _empty_reason(region: Region) -> Reason:
    """The constraint that emptied Ξ: the furthest step any cell reached."""
    codes = {k for k, v in region.reason_counts.items() if v}
    if not codes or codes == {1}:
        return Reason.NO_OMEGA2
    if codes <= {1, 2}:
        return Reason.NO_OMEGA1
    return Reason.NO_TASK
