"""Model-predictive swing generator: a QP over the remaining swing, solved with OSQP.

Section 5.3 of Jia, Gardner, Mu (IJRR 2019) replans the joint trajectories every camera
frame (Fig. 9): from the state (φ_a, ω_a, ψ_a) at t_a the arm must reach the batting state
(φ_k, ω_k) at t* = t_a + τ within the ranges (60). The paper interpolates with the quartic
(59) and checks it with (61)-(64); this module optimizes the whole remaining swing instead,
with the sparse QP of `wambat.trajectory.mpc.qp` (details and figures in
docs/trajectory-dynamics.md):

* knots every control period (Δ = 2 ms) at t* − (M − i) Δ, so successive cycles share
  their knots; state (θ, θ̇, θ̈) per knot and jerk per interval as variables, the exact
  constant-jerk dynamics as equality rows, box rows on every state and jerk;
* the QP sized to the remaining swing: one QP per horizon bucket (M = 25, 50, ... knots,
  `wambat.trajectory.mpc.buckets`), the smallest holding the swing, warm-started from the
  previous bucket's solution when a cycle changes bucket;
* from t_a to the first knot s after it (a lead-in shorter than Δ) the jerk is given: the
  previous plan's, or 0 (the arm keeps following its current trajectory, as in Fig. 9);
* cost Σ w_j (jerk / J_max)² Δ + w_a (θ̈ / Ψ_max)² Δ (smoothness and effort);
* optionally the joint torques, linearized about a reference plan with Pinocchio's RNEA
  derivatives, as inequality rows (`TorqueRows`), re-linearized a bounded number of times.

After OSQP the swing is rebuilt exactly from the start (`swing_knots`), moved onto the
terminal state exactly (`correct_terminal`) and checked exactly per segment
(`spline_violations`); these and `JerkSpline` live in `wambat.trajectory.mpc.spline`
(re-exported here).
"""

from __future__ import annotations

import dataclasses
import enum
import functools
import types
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, cast

import numpy as np

from wambat.errors import InputError
from wambat.trajectory.base import (
    CheckResult,
    JointLimits,
    StartState,
    Terminal,
    Violation,
    validate_limits,
    validate_problem,
)
from wambat.trajectory.intervals import IntervalUnion
from wambat.trajectory.mpc import kernels as _mpc_jit
from wambat.trajectory.mpc.buckets import DEFAULT_BUCKET_KNOTS, SwingQPBuckets
from wambat.trajectory.mpc.qp import (
    QPResult,
    QPStatus,
    SwingQP,
    SwingQPSettings,
    TorqueRows,
    knot_grid,
    segment_margins,
)
from wambat.trajectory.mpc.spline import (  # re-exported: the swing and its exact check
    JerkSpline,
    correct_terminal,  # noqa: F401
    integrate,  # noqa: F401
    limit_bounds,
    spline_violations,
    swing_knots,
    swing_lengths,
)
from wambat.validate import (
    choice,
    finite_array,
    non_negative,
    positive,
    positive_int,
    real_array,
)

if TYPE_CHECKING:
    from wambat.model.arm.protocol import ArmDynamics
    from wambat.trajectory.torque import TorqueCheck

__all__ = [
    "ArmMpc",
    "ArmPlan",
    "JerkSpline",
    "MpcGenerator",
    "MpcStatus",
    "QPResult",
    "QPStatus",
    "SwingQP",
    "SwingQPSettings",
    "TorqueRows",
    "knot_grid",
    "segment_margins",
    "spline_violations",
]

# ---------------------------------------------------------------------- the generator

_FAILURE_FLAGS = {QPStatus.INFEASIBLE: Violation.DURATION,
                  QPStatus.HORIZON_TOO_SHORT: Violation.DURATION,
                  QPStatus.TIME_LIMIT: Violation.SOLVER,
                  QPStatus.MAX_ITERATIONS: Violation.SOLVER,
                  QPStatus.SOLVER_ERROR: Violation.SOLVER}


class MpcGenerator:
    """The OSQP swing QP behind the shared generator interface (`wambat.trajectory.base`).

    One joint at a time (the kinematic limits decouple the joints; `ArmMpc` couples them
    through the torques). One single-joint `SwingQP` is kept per `JointLimits`, so repeated
    calls warm-start. Batches are looped over (one QP per element).
    `reachable_velocities` / `reachable_angles` are a sampled search: per φ (or ω), one QP
    with the other terminal value free finds a reachable point, then bisection over the
    other value, each step one QP feasibility test (solved and passing the exact segment
    check), to within `bisection_tol`. The QP's feasible set is convex, so the result is one
    interval; it is an inner approximation (both ends are verified reachable states).
    """

    name = "mpc"

    def __init__(self, settings: SwingQPSettings | None = None, bisection_tol: float = 1e-3):
        self.settings = settings or SwingQPSettings()
        self.bisection_tol = positive("bisection_tol", bisection_tol)
        self._qps: dict[tuple, SwingQP] = {}

    def qp(self, limits: JointLimits) -> SwingQP:
        """The cached single-joint QP for `limits`."""
        key = tuple(tuple(float(v) for v in getattr(limits, f))
                    for f in ("angle", "velocity", "acceleration", "jerk", "torque"))
        if key not in self._qps:
            self._qps[key] = SwingQP([limits], self.settings)
        return self._qps[key]

    def _solve_one(self, qp: SwingQP, start: np.ndarray, angle: tuple[float, float],
                   velocity: tuple[float, float], tau: float
                   ) -> tuple[QPStatus, np.ndarray | None, np.ndarray | None]:
        """Solve one element; returns (status, knots, lengths) of the swing (None if failed).

        A terminal equality is met exactly (`correct_terminal`); a range keeps OSQP's value.
        """
        res = qp.solve(start[None], np.array([angle]), np.array([velocity]), tau)
        if res.status is QPStatus.MAX_ITERATIONS:
            # the warm start came from an unrelated problem: ADMM can stall; once cold
            qp.reset()
            res = qp.solve(start[None], np.array([angle]), np.array([velocity]), tau)
        if res.status is not QPStatus.SOLVED:
            return res.status, None, None
        for refined in (False, True):
            end = res.knots[0, -1]
            phi = angle[0] if angle[0] == angle[1] else end[0]
            omega = velocity[0] if velocity[0] == velocity[1] else end[1]
            knots, lengths = swing_knots(start[None], res, qp.spacing,
                                         (np.array([phi]), np.array([omega])))
            if refined or spline_violations(knots[0], lengths, qp.limits[0]) == 0:
                break
            more = qp.refine()     # eps-accurate was not enough for the exact check
            if more.status is not QPStatus.SOLVED:
                break
            res = more
        return res.status, knots[0], lengths

    def plan(self, start: StartState, terminal: Terminal, tau: float,
             limits: JointLimits) -> JerkSpline:
        """The QP's trajectories, batch = broadcast of start and terminal; see `JerkSpline`."""
        phi_a, omega_a, psi_a, tau = validate_problem(start, tau, limits, terminal)
        qp = self.qp(limits)
        lengths = swing_lengths(tau, qp.spacing)
        arrays = np.broadcast_arrays(phi_a, omega_a, psi_a, np.asarray(terminal.angle, float),
                                     np.asarray(terminal.velocity, float))
        shape = arrays[0].shape
        flat = [a.reshape(-1) for a in arrays]
        knots = np.full((len(flat[0]), len(lengths) + 1, 3), np.nan)
        reason = np.zeros(len(flat[0]), dtype=np.int64)
        status = np.empty(len(flat[0]), dtype=object)
        for n in range(len(flat[0])):
            x0 = np.array([flat[0][n], flat[1][n], flat[2][n]])
            phi, omega = flat[3][n], flat[4][n]
            lo, hi = np.array([limits.angle, limits.velocity], dtype=float).T
            outside = ((Violation.ANGLE if not lo[0] <= phi <= hi[0] else Violation.NONE)
                       | (Violation.VELOCITY if not lo[1] <= omega <= hi[1] else Violation.NONE))
            if outside:   # eq. (58): the terminal state itself is out of range; no QP
                status[n] = QPStatus.INFEASIBLE.value
                reason[n] = int(outside)
                continue
            st, kn, _ = self._solve_one(qp, x0, (phi, phi), (omega, omega), tau)
            status[n] = st.value
            if kn is None:
                reason[n] = int(_FAILURE_FLAGS[st])
                continue
            knots[n] = kn
            reason[n] = spline_violations(kn, lengths, limits)
        times = np.concatenate([[0.0], np.cumsum(lengths)])
        return JerkSpline(times, knots.reshape(shape + knots.shape[1:]),
                          (reason == 0).reshape(shape), reason.reshape(shape),
                          status.reshape(shape))

    def check(self, start: StartState, terminal: Terminal, tau: float,
              limits: JointLimits) -> CheckResult:
        """Whether the QP reaches each (φ_k, ω_k) at t* within the limits (one QP each)."""
        traj = self.plan(start, terminal, tau, limits)
        return CheckResult(np.asarray(traj.ok), np.asarray(traj.reason))

    def _feasible(self, qp: SwingQP, x0: np.ndarray, angle: tuple[float, float],
                  velocity: tuple[float, float], tau: float, limits: JointLimits
                  ) -> np.ndarray | None:
        """Terminal (θ, θ̇) of a verified trajectory meeting the ranges, or None."""
        _, kn, lengths = self._solve_one(qp, x0, angle, velocity, tau)
        if kn is None or lengths is None or spline_violations(kn, lengths, limits) != 0:
            return None
        return kn[-1, :2]

    def _reachable(self, start: StartState, tau: float, limits: JointLimits,
                   fixed: np.ndarray | float, fixed_is_angle: bool) -> IntervalUnion:
        phi_a, omega_a, psi_a, tau = validate_problem(start, tau, limits)
        qp = self.qp(limits)
        fixed = real_array("phi" if fixed_is_angle else "omega", fixed)   # NaN: skipped
        arrays = np.broadcast_arrays(phi_a, omega_a, psi_a, fixed)
        shape = arrays[0].shape
        flat = [a.reshape(-1) for a in arrays]
        lo = np.full(len(flat[0]), np.nan)
        hi = np.full(len(flat[0]), np.nan)
        free_lo, free_hi = limits.velocity if fixed_is_angle else limits.angle
        free_range = (free_lo, free_hi)
        free = 1 if fixed_is_angle else 0

        def probe(x0: np.ndarray, value: float, rng: tuple[float, float]) -> np.ndarray | None:
            pair = (value, value)
            if fixed_is_angle:
                return self._feasible(qp, x0, pair, rng, tau, limits)
            return self._feasible(qp, x0, rng, pair, tau, limits)

        for n in range(len(flat[0])):
            x0 = np.array([flat[0][n], flat[1][n], flat[2][n]])
            value = float(flat[3][n])
            if not np.isfinite(value):
                continue
            seed = probe(x0, value, free_range)
            if seed is None:
                continue
            inner = float(seed[free])
            ends = []
            for edge in free_range:
                good, bad = inner, float(edge)
                if probe(x0, value, (bad, bad)) is not None:
                    good = bad
                else:
                    while abs(bad - good) > self.bisection_tol:
                        mid = 0.5 * (good + bad)
                        if probe(x0, value, (mid, mid)) is not None:
                            good = mid
                        else:
                            bad = mid
                ends.append(good)
            lo[n], hi[n] = ends
        return IntervalUnion.from_bounds(lo.reshape(shape), hi.reshape(shape))

    def reachable_velocities(self, start: StartState, tau: float, limits: JointLimits,
                             phi: np.ndarray | float) -> IntervalUnion:
        """For each terminal angle φ_k, the ω_k the QP reaches (sampled search + bisection)."""
        return self._reachable(start, tau, limits, phi, fixed_is_angle=True)

    def reachable_angles(self, start: StartState, tau: float, limits: JointLimits,
                         omega: np.ndarray | float) -> IntervalUnion:
        """For each terminal velocity ω_k, the φ_k the QP reaches (sampled search + bisection)."""
        return self._reachable(start, tau, limits, omega, fixed_is_angle=False)


# ---------------------------------------------------------------------- both joints, torques

@dataclass(frozen=True)
class _TorqueSetup:
    """What the exact torque check of a plan needs (not the planner: a plan that checks
    later keeps only this alive)."""

    arm: ArmDynamics
    limits: tuple[JointLimits, JointLimits]
    method: str
    step: float            # [s]
    tolerance: float       # [N m]
    planar: np.ndarray | None   # the closed form's parameters for the compiled check
    lo: np.ndarray         # (2,) [N m]
    hi: np.ndarray


@functools.cache
def _torque_module() -> types.ModuleType:
    """`wambat.trajectory.torque` (imported on first use: it imports Pinocchio)."""
    from wambat.trajectory import torque as torque_mod

    return torque_mod


def _torque_check(setup: _TorqueSetup, traj: JerkSpline, tau: float) -> TorqueCheck:
    """`check_torque(arm, traj, tau, step, limits, method, tol)`, compiled (one pass, the
    same sample times) for the closed form with numba."""
    torque_mod = _torque_module()
    if setup.planar is None:
        return torque_mod.check_torque(setup.arm, traj, tau, setup.step, setup.limits,
                                       setup.method, tol=setup.tolerance)
    times, tau_s, worst, ex, peak = _mpc_jit.torque_check(
        traj.times, traj._segments, float(tau), setup.step, setup.planar, setup.lo, setup.hi)
    e1, e2 = ex.tolist()
    ok = e1 <= setup.tolerance and e2 <= setup.tolerance     # NaN: not ok
    return torque_mod.TorqueCheck(ok, ex, times[worst], peak, times, tau_s)


class MpcStatus(enum.Enum):
    """Outcome of an `ArmMpc` plan."""

    SOLVED = "solved"                    # kinematic limits exactly, torques within tolerance
    INFEASIBLE = "infeasible"            # OSQP: the (linearized) constraints cannot be met
    MAX_ITERATIONS = "max_iterations"    # OSQP stopped before converging
    TIME_LIMIT = "time_limit"            # OSQP ran out of its time budget
    SOLVER_ERROR = "solver_error"
    LIMIT_VIOLATION = "limit_violation"  # OSQP solved, but its accuracy left a range exceeded
    TORQUE_LIMIT = "torque_limit"        # kinematically fine; exact torques still over


@dataclass(frozen=True)
class ArmPlan:
    """A two-joint swing from `ArmMpc.plan`.

    trajectory: `JerkSpline` with batch (2,) (joints J1, J2), or None if no QP solved;
    iterations: OSQP iterations over all SQP steps; qp_solves: SQP steps; solve_time: OSQP's
    time [s]; torque: the exact check (`wambat.trajectory.torque.TorqueCheck`) of the
    final trajectory, or None. Without torque limits the plan does not need the check: it
    is then computed on first read of `torque` (`_torque` holds the check or, until then,
    the call computing it).
    """

    status: MpcStatus
    trajectory: JerkSpline | None
    iterations: int
    qp_solves: int
    solve_time: float
    _torque: object | None = dataclasses.field(default=None, repr=False, compare=False)

    @functools.cached_property
    def torque(self) -> TorqueCheck | None:
        """The exact torque check of the final trajectory (`TorqueCheck`), or None."""
        check = self._torque
        return cast("TorqueCheck | None", check() if callable(check) else check)

    def __getstate__(self) -> dict:
        """Pickled with the check computed (not with the planner that computes it)."""
        state = dict(self.__dict__)
        state["_torque"] = state.pop("torque", None) or self.torque
        return state


class ArmMpc:
    """The swing QP for both joints, optionally with the torque limits (SQP-like).

    arm: an `ArmDynamics` (`wambat.model.arm.Arm`: dynamics and `.limits`; its compiled
    closed-form torque check is used when `arm.closed_form_dynamics`); limits: override the
    two JointLimits.
    Each `plan` warm-starts OSQP from the previous plan, and linearizes the torques about the
    previous plan (sampled `elapsed` later) when the start lies on it, else about the
    kinematic solution; then up to `sqp_iterations` times: solve, measure the exact torques
    every `check_step` s (`check_torque` with `torque_method`: "closed_form", equal to
    Pinocchio's RNEA to 1e-9 N m, or "rnea" itself), shrink the rows' ranges by the excess
    found between knots, re-linearize about the new solution. "The previous plan" is the last
    one returned SOLVED (the one the arm follows; others are dropped by the planner).
    bucket_knots: the QP is sized to the remaining swing, one `SwingQP` per horizon of a
    multiple of this many intervals (`_mpc_buckets.SwingQPBuckets`, all set up here; ≥ M:
    one QP over max_horizon).
    """

    def __init__(self, arm: ArmDynamics, settings: SwingQPSettings | None = None,
                 limits: Sequence[JointLimits] | None = None, torque_limits: bool = True,
                 sqp_iterations: int = 5, torque_tolerance: float = 1e-3,
                 check_step: float = 5e-4, torque_method: str = "closed_form",
                 torque_stride: int = 10, bucket_knots: int = DEFAULT_BUCKET_KNOTS):
        from wambat.trajectory import torque as torque_mod

        self._torque = torque_mod
        self.arm = arm
        self._limits = tuple(arm.limits if limits is None else limits)
        for j, lim in enumerate(self._limits):
            validate_limits(lim, f"limits[{j}]")
        self.sqp_iterations = positive_int("sqp_iterations", sqp_iterations)
        self.settings = settings or SwingQPSettings()
        if not isinstance(torque_limits, bool):
            raise InputError(f"torque_limits = {torque_limits!r} must be True or False")
        self.torque_limits = torque_limits
        torque_tolerance = positive("torque_tolerance", torque_tolerance)
        check_step = positive("check_step", check_step)
        torque_method = choice("torque_method", torque_method, torque_mod.METHODS)
        self.torque_stride = positive_int("torque_stride", torque_stride)
        # one QP per horizon bucket of `bucket_knots` intervals, all set up here; a cycle
        # uses the smallest holding the remaining swing (`_mpc_buckets`)
        self.qp = SwingQPBuckets(self.limits, self.settings, with_torque=torque_limits,
                                 bucket_knots=bucket_knots)
        self._previous: JerkSpline | None = None
        self._margin = np.zeros(2)
        self._rows: TorqueRows | None = None
        # prepared once: the exact check's bounds, the start's ranges (θ, θ̇, θ̈) per joint
        self._bounds = limit_bounds(self.limits, 3)
        ranges = np.array([[lim.angle, lim.velocity, lim.acceleration] for lim in self.limits],
                          dtype=float)                                   # (2, 3, 2)
        self._start_ranges = (tuple(ranges[..., 0].ravel().tolist()),
                              tuple(ranges[..., 1].ravel().tolist()))
        self._lo4 = np.ascontiguousarray(self._bounds[0].reshape(4, -1))
        self._hi4 = np.ascontiguousarray(self._bounds[1].reshape(4, -1))
        params = None           # the closed form's parameters for the compiled torque check
        if (torque_method == "closed_form" and _mpc_jit.available()
                and arm.closed_form_dynamics):
            planar = arm.planar
            params = np.array([float(getattr(planar, f)) for f in (
                "l1", "m1", "r1", "beta1", "inertia1", "m2", "r2", "beta2", "inertia2",
                "gravity")])
        self._torque_setup = _TorqueSetup(
            arm, self.limits, torque_method, check_step, torque_tolerance, params,
            np.array([lim.torque[0] for lim in self.limits], dtype=float),
            np.array([lim.torque[1] for lim in self.limits], dtype=float))

    # fixed at construction (a plan checked later keeps them: `_TorqueSetup`), so read-only
    @property
    def limits(self) -> tuple:
        """The two joints' `JointLimits`."""
        return self._limits

    @property
    def check_step(self) -> float:
        """[s] time step of the exact torque check."""
        return self._torque_setup.step

    @property
    def torque_tolerance(self) -> float:
        """[N m] by how much the exact torques may exceed their ranges."""
        return self._torque_setup.tolerance

    @property
    def torque_method(self) -> str:
        """How the exact check computes the torques ("closed_form" or "rnea")."""
        return self._torque_setup.method

    def _start_outside(self, start: np.ndarray) -> bool:
        """Whether a (finite) start (2, 3) leaves its joint's θ, θ̇, θ̈ ranges (on floats:
        six values, cheaper than NumPy's calls)."""
        for x, lo, hi in zip(start.ravel().tolist(), self._start_ranges[0],
                             self._start_ranges[1], strict=True):
            if not lo <= x <= hi:
                return True
        return False

    def reset(self) -> None:
        """Forget the previous plan (the next one starts cold)."""
        self._previous = None
        self._margin = np.zeros(2)
        self._rows = None
        self.qp.reset()

    def _linearize(self, ref: np.ndarray, margin: np.ndarray) -> TorqueRows:
        """Torque rows about the states ref (2, M+1, 3) at the knots of a bucket of M
        intervals: τ̄ at every knot (closed form, equal to RNEA to 1e-9 N m), the Jacobians
        from Pinocchio's RNEA derivatives at every `torque_stride`-th knot (and the last),
        linear in between."""
        m = ref.shape[1] - 1
        phi, omega, alpha = ref[:, :, 0].T, ref[:, :, 1].T, ref[:, :, 2].T
        at = np.unique(np.append(np.arange(0, m + 1, self.torque_stride), m))
        _, dq, dv, da = self._torque.rnea_linearization(self.arm, phi[at], omega[at], alpha[at])
        knots = np.arange(m + 1)

        def spread(d: np.ndarray) -> np.ndarray:
            flat = d.reshape(len(at), -1)
            return np.stack([np.interp(knots, at, col) for col in flat.T], axis=-1).reshape(
                (m + 1,) + d.shape[1:])

        tau = self.arm.inverse_dynamics(phi, omega, alpha)
        return TorqueRows(tau, spread(dq), spread(dv), spread(da), ref, margin.copy())

    def _guess(self, qp: SwingQP, prev: JerkSpline, tau: float, shift: float) -> np.ndarray:
        """(2, M+1, 3) states at qp's knots: the previous plan sampled at the new knots.

        `SwingQP.solve` keeps only its θ̈ after the first knot s: it pins the knots up to s,
        integrates θ and θ̇ exactly from there and moves the swing onto the new terminal
        state by the least-norm jerk change (with the duals), `_mpc_warm.terminal_step`.
        """
        if _mpc_jit.available():    # (3, 2, M+1) -> (2, M+1, 3), the values of `sample`
            n, h0 = knot_grid(tau, qp.spacing)
            return _mpc_jit.sample_knots(prev.times, prev._segments, qp.m, n, h0, qp.spacing,
                                         shift).transpose(1, 2, 0)
        return np.stack(prev.sample(np.maximum(qp.knot_offsets(tau) + shift, 0.0)), axis=-1)

    def _rebuild(self, start: np.ndarray, res: QPResult, terminal: np.ndarray
                 ) -> tuple[JerkSpline, np.ndarray]:
        """(the swing as a `JerkSpline`, its `Violation` flags (2,)): rebuilt exactly from
        OSQP's jerks onto the terminal state (`swing_knots`) and checked exactly per segment
        (`spline_violations`); compiled (`_mpc_jit.rebuild_checked`) when numba imports."""
        spacing = self.qp.spacing
        if _mpc_jit.available():
            knots, times, segments, reason = _mpc_jit.rebuild_checked(
                start, res.knots[:, 0, 2].copy(), res.jerks, spacing, float(res.lead_in),
                terminal, self._lo4, self._hi4, 1e-9)
            return JerkSpline._with_segments(times, knots, reason == 0, reason,
                                             segments), reason
        knots, lengths = swing_knots(start, res, spacing, (terminal[:, 0], terminal[:, 1]))
        reason = spline_violations(knots, lengths, self.limits, bounds=self._bounds)
        times = np.concatenate([[0.0], np.cumsum(lengths)])
        return JerkSpline(times, knots, reason == 0, reason), reason

    def _check_torque(self, traj: JerkSpline, tau: float) -> TorqueCheck:
        """`check_torque(arm, traj, tau, check_step, limits, torque_method, tol)`: with the
        closed form and numba, the samples, torques and the worst excess in one compiled
        pass (`_mpc_jit.torque_check`: the same formula and reduction)."""
        return _torque_check(self._torque_setup, traj, tau)

    def _reference(self, qp: SwingQP, traj: JerkSpline, tau: float, shift: float
                   ) -> np.ndarray:
        """(2, M+1, 3) states of `traj` at qp's knots; `traj` starts `shift` s earlier."""
        return np.stack(traj.sample(qp.knot_offsets(tau) + shift), axis=-1)

    def _kept_rows(self, qp: SwingQP, margin: np.ndarray) -> TorqueRows | None:
        """The previous cycle's torque rows for qp's knots (t* kept: the same knot times),
        with `margin`: the same arrays in the same bucket (no matrix update), their last
        M + 1 knots in a smaller one; None if qp is longer than they are."""
        rows = self._rows
        if rows is None:
            return None
        size = rows.tau.shape[0]
        n1 = qp.m + 1
        if size < n1:
            return None
        if size == n1:
            return TorqueRows(rows.tau, rows.d_angle, rows.d_velocity, rows.d_acceleration,
                              rows.reference, margin.copy())
        tail = slice(size - n1, size)
        return TorqueRows(rows.tau[tail], rows.d_angle[tail], rows.d_velocity[tail],
                          rows.d_acceleration[tail], rows.reference[:, tail], margin.copy())

    def plan(self, start: np.ndarray, terminal: np.ndarray, tau: float,
             start_jerk: np.ndarray | None = None, elapsed: float | None = None) -> ArmPlan:
        """Plan both joints from start (2, 3) (φ_a, ω_a, ψ_a per joint) to terminal (2, 2)
        (φ_k, ω_k per joint) at t* = t_a + tau [s]. Bad input raises InputError.

        elapsed [s]: time from the previous plan's t_a to this t_a (default: the change of τ,
        i.e. t* kept); start_jerk (2,): jerk of the lead-in to the first knot (default: the
        previous plan's jerk at t_a when the start lies on it, else 0).
        """
        start = finite_array("start", start, shape=(2, 3), exact=True)
        terminal = finite_array("terminal", terminal, shape=(2, 2), exact=True)
        tau = positive("tau", tau)
        self.qp.full.grid(tau)      # raises for a swing beyond the horizon, before select
        if self._start_outside(start):
            for j, lim in enumerate(self.limits):   # raises, naming the value and range
                validate_problem(StartState(*start[j]), tau, lim, Terminal(*terminal[j]))
        prev = self._previous
        if elapsed is not None:
            shift = non_negative("elapsed", elapsed)     # 0: a re-plan at the same t_a
        else:
            shift = prev.duration - tau if prev is not None else 0.0
        on_previous = False
        if prev is not None and 0.0 <= shift <= prev.duration:
            if _mpc_jit.available():    # (2, 4) state at t_a and the segment's jerk
                at, deviation = _mpc_jit.state_and_deviation(prev.times, prev._segments,
                                                             shift, start)
                on_previous = deviation <= 1e-9
            else:
                at = prev._gather(shift)[0]                   # (2, 4) segment at t_a
                on_previous = bool(np.max(np.abs(np.stack(prev.sample(shift), axis=-1)
                                                 - start)) <= 1e-9)
        if start_jerk is None:
            start_jerk = at[:, 3] if on_previous else np.zeros(2)
        start_jerk = finite_array("start_jerk", start_jerk, shape=(2,), exact=True)
        angle, velocity = np.repeat(terminal.T[:, :, None], 2, axis=2)   # (2, 2) lo = hi
        # the excess found between knots in the previous cycle is kept as the rows' margin
        margin = self._margin.copy() if on_previous else np.zeros(2)
        rows = None
        guess = None
        qp = self.qp.select(tau)        # the bucket of this swing's length
        if on_previous:
            assert prev is not None        # on_previous: the start lies on prev
            # read by the fallback warm start only (`SwingQP.solve`): sampled when needed
            guess = functools.partial(self._guess, qp, prev, tau, shift)
        if self.torque_limits and prev is not None and on_previous:
            same_knots = abs(shift - (prev.duration - tau)) < 1e-9     # t* kept
            if same_knots and self._rows is not None:
                # the knots sit at the same times: keep the linearization (in the same
                # bucket A is unchanged, no refactorization); the exact check below decides
                # whether it still holds
                rows = self._kept_rows(qp, margin)
            if rows is None:
                rows = self._linearize(self._reference(qp, prev, tau, shift), margin)
        iterations, solves, osqp_time = 0, 0, 0.0
        best: tuple | None = None
        failure = MpcStatus.SOLVER_ERROR
        for _ in range(self.sqp_iterations + 1):
            res = qp.solve(start, angle, velocity, tau, start_jerk, torque=rows, guess=guess)
            guess = None
            iterations += res.iterations
            solves += 1
            osqp_time += res.solve_time
            if res.status is not QPStatus.SOLVED:
                failure = (MpcStatus.INFEASIBLE if res.status is QPStatus.HORIZON_TOO_SHORT
                           else MpcStatus(res.status.value))
                break
            traj, reason = self._rebuild(start, res, terminal)
            if reason.any():   # eps-accurate was not enough for the exact check
                more = qp.refine()
                iterations += more.iterations
                osqp_time += more.solve_time
                if more.status is QPStatus.SOLVED:
                    res = more
                    traj, reason = self._rebuild(start, res, terminal)
            if not self.torque_limits:   # the check decides nothing: on first read
                best = (traj, functools.partial(_torque_check, self._torque_setup, traj, tau))
                break
            check = self._check_torque(traj, tau)
            best = (traj, check)
            if check.ok:
                break
            if rows is not None:  # the rows held at the knots; the rest is between them
                margin = margin + np.maximum(check.excess, 0.0)
            rows = self._linearize(self._reference(qp, traj, tau, 0.0), margin)
        if best is None:
            return ArmPlan(failure, None, iterations, solves, osqp_time, None)
        traj, check = best
        if not traj.ok.all():
            status = MpcStatus.LIMIT_VIOLATION
        elif self.torque_limits and not check.ok:
            status = MpcStatus.TORQUE_LIMIT
        else:
            status = MpcStatus.SOLVED
        if status is MpcStatus.SOLVED:   # the plan the arm will follow
            self._previous = traj
            self._margin = margin
            self._rows = rows
        return ArmPlan(status, traj, iterations, solves, osqp_time, check)
