"""ruckig as a joint-trajectory generator: cross-validation of the quartic and a drop-in.

ruckig (community version 0.19) computes jerk-limited, time-optimal trajectories between
full states (angle, velocity, acceleration) under velocity, acceleration and jerk limits.
Its community version accepts position limits but silently ignores them, so every
trajectory's angle range is checked against Φ here; one that leaves Φ fails with
`Violation.ANGLE`. The range is computed exactly from ruckig's constant-jerk phases (the
velocity roots inside each phase): ruckig 0.19's own `position_extrema` was measured to
miss the true extreme by up to ~5e-3 rad on ordinary trajectories, so it is not used.

- `solve(...)`: one ruckig trajectory from the start state at t_a to (φ_k, ω_k, α) with
  `minimum_duration = τ` (or time-optimal), and its time-optimal duration.
- `min_durations(...)`: time-optimal durations of many cases (a loop over ruckig calls).
- `RuckigGenerator`: the common interface. "Reachable at t*" means: for some terminal
  acceleration α ∈ Ψ, ruckig's trajectory with minimum_duration = τ ends exactly at τ and
  stays inside Φ. α is searched on a grid over Ψ (plus the quartic's terminal acceleration,
  eq. (63)), and the reachable set of ω_k per φ_k is found by sampling ω_k on a grid and
  bisecting each pass/fail boundary: a sampled search, not a closed form. It is a lower bound
  of what a jerk-limited arm can reach (ruckig's profile is one choice among many).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import ruckig

from wambat.trajectory.base import (
    CheckResult,
    JointLimits,
    StartState,
    Terminal,
    Violation,
    validate_problem,
)
from wambat.trajectory.intervals import IntervalUnion
from wambat.trajectory.roots import root_candidates
from wambat.validate import integer, positive

Num = np.ndarray | float   # a scalar or an array of them (broadcast)

__all__ = ["RuckigGenerator", "RuckigTrajectory", "min_durations", "quartic_terminal_acceleration",
           "Phases", "ruckig_preconditions", "solve"]

DURATION_TOL = 1e-9     # relative slack for "ends exactly at τ" [-]
ANGLE_TOL = 1e-12       # slack on Φ for the position extrema [rad]


def ruckig_preconditions(start_velocity: Num, start_acceleration: Num, target_velocity: Num,
                         target_acceleration: Num, jerk: Num, limits: JointLimits
                         ) -> tuple[np.ndarray, np.ndarray]:
    """Where ruckig's time-optimality holds: (current_ok, target_ok) (arrays broadcast).

    Measured here and consistent with ruckig's messages: ruckig refuses a target state from
    which, run backwards with the jerk limit until the acceleration is zero, the velocity
    would leave Ω ("will inevitably have reached a velocity ... from the target kinematic
    state"): target_ok = ω − α|α|/(2J) ∈ Ω. And when the current state, run forwards the same
    way, would leave Ω, ruckig first brakes and is no longer time-optimal:
    current_ok = ω_a + ψ_a|ψ_a|/(2J) ∈ Ω. The quartic knows neither condition (it starts at
    t_a and ends at t*), so the cross-validation holds where both are true.
    """
    lo, hi = limits.velocity
    ahead = start_velocity + start_acceleration * np.abs(start_acceleration) / (2.0 * jerk)
    behind = target_velocity - target_acceleration * np.abs(target_acceleration) / (2.0 * jerk)
    return (ahead >= lo) & (ahead <= hi), (behind >= lo) & (behind <= hi)


def quartic_terminal_acceleration(phi_a: Num, omega_a: Num, psi_a: Num, phi: Num, omega: Num,
                                  tau: float) -> Num:
    """θ̈(t*) of the quartic to (φ, ω): eq. (63)'s middle term [rad/s²] (arrays broadcast)."""
    return (-12.0 * phi / tau**2 + 6.0 * omega / tau
            + (12.0 * phi_a / tau**2 + 6.0 * omega_a / tau + psi_a))


class _Solver:
    """One reusable 1-DOF ruckig instance (offline `calculate`) with its input."""

    def __init__(self) -> None:
        self.otg = ruckig.Ruckig(1)
        self.inp = ruckig.InputParameter(1)

    def run(self, start: tuple[float, float, float], target: tuple[float, float, float],
            limits: JointLimits, jerk: float, minimum_duration: float | None
            ) -> tuple[ruckig.Trajectory | None, str]:
        inp = self.inp
        inp.current_position, inp.current_velocity, inp.current_acceleration = (
            [start[0]], [start[1]], [start[2]])
        inp.target_position, inp.target_velocity, inp.target_acceleration = (
            [target[0]], [target[1]], [target[2]])
        inp.min_velocity, inp.max_velocity = [limits.velocity[0]], [limits.velocity[1]]
        inp.min_acceleration, inp.max_acceleration = ([limits.acceleration[0]],
                                                      [limits.acceleration[1]])
        inp.max_jerk = [jerk]
        inp.minimum_duration = minimum_duration
        traj = ruckig.Trajectory(1)
        try:
            result = self.otg.calculate(inp, traj)
        except ruckig.RuckigError as err:
            return None, str(err).strip()
        if result != ruckig.Result.Working:
            return None, str(result)
        return traj, ""


@dataclass(frozen=True)
class Phases:
    """A ruckig trajectory as constant-jerk phases (the braking pre-phase included).

    durations, jerk: (k,) [s, rad/s³]; angle, velocity, acceleration: (k,) state at each
    phase's start.
    """

    durations: np.ndarray
    jerk: np.ndarray
    angle: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray

    @classmethod
    def of(cls, traj: ruckig.Trajectory) -> Phases:
        prof = traj.profiles[0][0]
        rows = []
        brake = prof.brake
        if brake.duration > 0.0:
            # phase durations and jerks (2 or 7) with the states at their starts (one more)
            rows += [(t, j, p, v, a) for t, j, p, v, a in
                     zip(brake.t, brake.j, brake.p, brake.v, brake.a, strict=False) if t > 0.0]
        rows += [(t, j, p, v, a) for t, j, p, v, a in
                 zip(prof.t, prof.j, prof.p, prof.v, prof.a, strict=False) if t > 0.0]
        if not rows:
            rows = [(0.0, 0.0, prof.p[-1], prof.v[-1], prof.a[-1])]
        return cls(*(np.array(col, dtype=float) for col in zip(*rows, strict=True)))

    def at(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(angle, velocity, acceleration, jerk) at times s (any shape); past the end the
        last phase continues (extrapolation)."""
        ends = np.cumsum(self.durations)
        k = np.clip(np.searchsorted(ends, s, side="right"), 0, len(ends) - 1)
        dt = s - (ends - self.durations)[k]
        p, v, a, j = self.angle[k], self.velocity[k], self.acceleration[k], self.jerk[k]
        return (p + dt * (v + dt * (a / 2 + dt * j / 6)), v + dt * (a + dt * j / 2),
                a + dt * j, j)

    def angle_range(self) -> tuple[float, float]:
        """Exact (min, max) angle: phase boundaries and the velocity roots inside phases."""
        T = self.durations
        roots = root_candidates([self.velocity, self.acceleration, 0.5 * self.jerk])
        times = [np.zeros_like(T), T] + [np.where((r > 0) & (r < T), r, 0.0) for r in roots]
        values = np.concatenate([self.at_phase(t) for t in times])
        return float(values.min()), float(values.max())

    def at_phase(self, dt: np.ndarray) -> np.ndarray:
        """Angle at offsets dt (k,) into each phase."""
        return self.angle + dt * (self.velocity + dt * (self.acceleration / 2
                                                        + dt * self.jerk / 6))


@dataclass(frozen=True)
class RuckigTrajectory:
    """One ruckig trajectory from t_a (s = 0) with its status.

    duration: its length [s] (= τ when it reaches the state at t*); min_duration: the
    time-optimal duration without `minimum_duration`; angle_range: exact (min, max) [rad]
    from the phases (ruckig's own `position_extrema` was measured to be off by up to
    ~5e-3 rad in ruckig 0.19 and is not used).
    """

    duration: float
    min_duration: float
    ok: bool
    reason: int
    message: str
    angle_range: tuple[float, float]
    target_acceleration: float
    phases: Phases | None = field(repr=False, compare=False)

    def sample(self, s: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(angle, velocity, acceleration) at times s from t_a (any shape) [rad, rad/s, rad/s²]."""
        s = np.asarray(s, dtype=float)
        if self.phases is None:
            nan = np.full(s.shape, np.nan)
            return nan, nan, nan
        return self.phases.at(s)[:3]

    def jerk(self, s: np.ndarray | float) -> np.ndarray:
        """Jerk at times s [rad/s³] (piecewise constant)."""
        s = np.asarray(s, dtype=float)
        return np.full(s.shape, np.nan) if self.phases is None else self.phases.at(s)[3]


def solve(start: StartState, terminal: Terminal, tau: float, limits: JointLimits,
          target_acceleration: float | None = None, jerk: float | None = None,
          time_optimal: bool = False, _solver: _Solver | None = None) -> RuckigTrajectory:
    """ruckig from the (scalar) start state to (φ_k, ω_k, α) with minimum_duration = τ.

    α defaults to the quartic's terminal acceleration (eq. (63)); jerk [rad/s³] defaults to
    the config limit max(|jerk range|). time_optimal: no minimum duration. The result fails
    (ok False) with DURATION when it cannot end at τ, ANGLE when it leaves Φ (checked here:
    the community ruckig ignores position limits), ACCELERATION/VELOCITY when the target lies
    outside the limits, SOLVER on another ruckig error.
    """
    start_arrays = validate_problem(start, tau, limits, terminal)
    tau = start_arrays[3]
    phi, omega = float(terminal.angle), float(terminal.velocity)
    phi_a, omega_a, psi_a = (float(a) for a in start_arrays[:3])
    if target_acceleration is None:
        target_acceleration = float(quartic_terminal_acceleration(
            phi_a, omega_a, psi_a, phi, omega, tau))
    if jerk is None:
        jerk = float(max(-limits.jerk[0], limits.jerk[1]))
    solver = _solver or _Solver()
    a_t = float(target_acceleration)
    reason = Violation.NONE
    if not limits.velocity[0] <= omega <= limits.velocity[1]:
        reason |= Violation.VELOCITY
    if not limits.acceleration[0] <= a_t <= limits.acceleration[1]:
        reason |= Violation.ACCELERATION
    if not limits.angle[0] <= phi <= limits.angle[1]:
        reason |= Violation.ANGLE
    if reason:
        return RuckigTrajectory(np.nan, np.nan, False, int(reason), "target outside the limits",
                                (np.nan, np.nan), a_t, None)
    opt, msg = solver.run((phi_a, omega_a, psi_a), (phi, omega, a_t), limits, jerk, None)
    if opt is None:
        return RuckigTrajectory(np.nan, np.nan, False, int(Violation.SOLVER), msg,
                                (np.nan, np.nan), a_t, None)
    t_opt = opt.duration
    traj = opt
    if not time_optimal:
        traj, msg = solver.run((phi_a, omega_a, psi_a), (phi, omega, a_t), limits, jerk, tau)
        if traj is None:
            return RuckigTrajectory(np.nan, t_opt, False, int(Violation.SOLVER), msg,
                                    (np.nan, np.nan), a_t, None)
        if abs(traj.duration - tau) > DURATION_TOL * tau:
            reason |= Violation.DURATION
    phases = Phases.of(traj)
    angle_min, angle_max = phases.angle_range()
    if angle_min < limits.angle[0] - ANGLE_TOL or angle_max > limits.angle[1] + ANGLE_TOL:
        reason |= Violation.ANGLE
    return RuckigTrajectory(traj.duration, t_opt, not reason, int(reason), msg,
                            (angle_min, angle_max), a_t, phases)


def min_durations(start: StartState, terminal: Terminal, target_acceleration: np.ndarray,
                  limits: JointLimits, jerk: np.ndarray) -> np.ndarray:
    """Time-optimal ruckig durations [s] of many cases (NaN where ruckig fails).

    All arguments broadcast to one batch shape (jerk per case [rad/s³]); a Python loop over
    ruckig's `calculate` (its cost: `wambat bench trajectory`, docs/trajectory.md). Position
    limits are not involved.
    """
    arrays = np.broadcast_arrays(*start.arrays(), np.asarray(terminal.angle, float),
                                 np.asarray(terminal.velocity, float),
                                 np.asarray(target_acceleration, float), np.asarray(jerk, float))
    shape = arrays[0].shape
    flat = [a.ravel().tolist() for a in arrays]
    solver = _Solver()
    out = np.full(len(flat[0]), np.nan)
    for i, (pa, wa, sa, p, w, acc, j) in enumerate(zip(*flat, strict=True)):
        traj, _ = solver.run((pa, wa, sa), (p, w, acc), limits, j, None)
        if traj is not None:
            out[i] = traj.duration
    return out.reshape(shape)


def _reaches(solver: _Solver, start3: tuple[float, float, float], phi: float, omega: float,
             alphas: list[float], tau: float, limits: JointLimits, jerk: float) -> int:
    """Violation flags (0 = reachable) of (φ, ω) at exactly τ for the first α that works."""
    if not limits.angle[0] <= phi <= limits.angle[1]:
        return int(Violation.ANGLE)
    if not limits.velocity[0] <= omega <= limits.velocity[1]:
        return int(Violation.VELOCITY)
    reason = int(Violation.DURATION)
    for a_t in alphas:
        traj, _ = solver.run(start3, (phi, omega, a_t), limits, jerk, tau)
        if traj is None:
            reason = int(Violation.SOLVER)
            continue
        if abs(traj.duration - tau) > DURATION_TOL * tau:
            reason = int(Violation.DURATION)
            continue
        angle_min, angle_max = Phases.of(traj).angle_range()
        if angle_min < limits.angle[0] - ANGLE_TOL or angle_max > limits.angle[1] + ANGLE_TOL:
            reason = int(Violation.ANGLE)
            continue
        return 0
    return reason


class RuckigGenerator:
    """ruckig behind the common `Generator` interface (see the module docstring).

    n_acceleration: terminal accelerations tried on a uniform grid over Ψ (besides the
    quartic's); n_grid: samples of the free terminal variable over its range before
    bisection; n_bisect: bisection steps on each pass/fail boundary; jerk: jerk limit
    [rad/s³] (default: the joint's config range, max |jerk|).
    """

    name = "ruckig"

    def __init__(self, n_acceleration: int = 5, n_grid: int = 41, n_bisect: int = 20,
                 jerk: float | None = None):
        self.n_acceleration = integer("n_acceleration", n_acceleration, minimum=0)
        self.n_grid = integer("n_grid", n_grid, minimum=2)
        self.n_bisect = integer("n_bisect", n_bisect, minimum=0)
        self.jerk = None if jerk is None else positive("jerk", jerk)

    def _jerk(self, limits: JointLimits) -> float:
        return float(self.jerk if self.jerk is not None else max(-limits.jerk[0], limits.jerk[1]))

    def _alphas(self, start3, phi, omega, tau, limits) -> list[float]:
        lo, hi = limits.acceleration
        grid = list(np.linspace(lo, hi, self.n_acceleration)) if self.n_acceleration > 1 else []
        a_q = float(quartic_terminal_acceleration(start3[0], start3[1], start3[2], phi, omega,
                                                  tau))
        return ([a_q] if lo <= a_q <= hi else []) + [float(a) for a in grid]

    def plan(self, start: StartState, terminal: Terminal, tau: float,
             limits: JointLimits) -> RuckigTrajectory:
        """ruckig to (φ_k, ω_k) at exactly τ: the first terminal acceleration that works
        (the quartic's first), else the quartic's attempt with its failure reason."""
        phi_a, omega_a, psi_a, tau = validate_problem(start, tau, limits, terminal)
        start3 = (float(phi_a), float(omega_a), float(psi_a))
        phi, omega = float(terminal.angle), float(terminal.velocity)
        solver = _Solver()
        first = None
        for a_t in self._alphas(start3, phi, omega, tau, limits):
            traj = solve(StartState(*start3), Terminal(phi, omega), tau, limits, a_t,
                         self._jerk(limits), _solver=solver)
            if traj.ok:
                return traj
            first = first or traj
        return first or solve(StartState(*start3), Terminal(phi, omega), tau, limits,
                              jerk=self._jerk(limits), _solver=solver)

    def check(self, start: StartState, terminal: Terminal, tau: float,
              limits: JointLimits) -> CheckResult:
        """Whether each (φ_k, ω_k) is reached at exactly τ (some α on the grid), in a loop."""
        phi_a, omega_a, psi_a, tau = validate_problem(start, tau, limits, terminal)
        arrays = np.broadcast_arrays(phi_a, omega_a, psi_a, np.asarray(terminal.angle, float),
                                     np.asarray(terminal.velocity, float))
        solver = _Solver()
        jerk = self._jerk(limits)
        reason = np.zeros(arrays[0].size, dtype=np.int64)
        columns = (a.ravel().tolist() for a in arrays)
        for i, (pa, wa, sa, p, w) in enumerate(zip(*columns, strict=True)):
            alphas = self._alphas((pa, wa, sa), p, w, tau, limits)
            reason[i] = _reaches(solver, (pa, wa, sa), p, w, alphas, tau, limits, jerk)
        flags = reason.reshape(arrays[0].shape)
        return CheckResult(flags == 0, flags)

    def _reachable(self, start, tau, limits, given, free: str) -> IntervalUnion:
        phi_a, omega_a, psi_a, tau = validate_problem(start, tau, limits)
        arrays = np.broadcast_arrays(phi_a, omega_a, psi_a, np.asarray(given, float))
        shape = arrays[0].shape
        lo_r, hi_r = limits.velocity if free == "velocity" else limits.angle
        grid = np.linspace(lo_r, hi_r, self.n_grid)
        solver = _Solver()
        jerk = self._jerk(limits)

        def passes(start3, g, x) -> bool:
            phi, omega = (g, x) if free == "velocity" else (x, g)
            alphas = self._alphas(start3, phi, omega, tau, limits)
            return _reaches(solver, start3, phi, omega, alphas, tau, limits, jerk) == 0

        def boundary(start3, g, x_in, x_out) -> float:
            for _ in range(self.n_bisect):
                mid = 0.5 * (x_in + x_out)
                if passes(start3, g, mid):
                    x_in = mid
                else:
                    x_out = mid
            return x_in

        rows = []
        for pa, wa, sa, g in zip(*(a.ravel().tolist() for a in arrays), strict=True):
            start3 = (pa, wa, sa)
            ok = [passes(start3, g, float(x)) for x in grid]
            intervals = []
            i = 0
            while i < len(grid):
                if not ok[i]:
                    i += 1
                    continue
                k = i
                while k + 1 < len(grid) and ok[k + 1]:
                    k += 1
                left = float(grid[i]) if i == 0 else boundary(start3, g, float(grid[i]),
                                                              float(grid[i - 1]))
                right = float(grid[k]) if k == len(grid) - 1 else boundary(
                    start3, g, float(grid[k]), float(grid[k + 1]))
                intervals.append((left, right))
                i = k + 1
            rows.append(intervals)
        m = max(1, max(len(r) for r in rows))
        lo = np.full((len(rows), m), np.nan)
        hi = np.full((len(rows), m), np.nan)
        for n, r in enumerate(rows):
            for q, (a, b) in enumerate(r):
                lo[n, q], hi[n, q] = a, b
        return IntervalUnion(lo.reshape(shape + (m,)), hi.reshape(shape + (m,)))

    def reachable_velocities(self, start: StartState, tau: float, limits: JointLimits,
                             phi: np.ndarray | float) -> IntervalUnion:
        """For each φ_k, the ω_k ruckig reaches at exactly τ (sampled search + bisection)."""
        return self._reachable(start, tau, limits, phi, "velocity")

    def reachable_angles(self, start: StartState, tau: float, limits: JointLimits,
                         omega: np.ndarray | float) -> IntervalUnion:
        """For each ω_k, the φ_k ruckig reaches at exactly τ (sampled search + bisection)."""
        return self._reachable(start, tau, limits, omega, "angle")
