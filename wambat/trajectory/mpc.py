"""Model-predictive swing generator: a QP over the remaining swing, solved with OSQP.

Section 5.3 of Jia, Gardner, Mu (IJRR 2019) replans the joint trajectories every camera
frame (Fig. 9): from the state (φ_a, ω_a, ψ_a) at t_a the arm must reach the batting state
(φ_k, ω_k) at t* = t_a + τ within the ranges (60). The paper interpolates with the quartic
(59) and checks it with (61)-(64); this module optimizes the whole remaining swing instead.
The QP as built (details and measurements in docs/trajectory-dynamics.md):

* a fixed grid of knots i = 0..M at t* − (M − i) Δ, Δ = b control periods (b = 10: 20 ms),
  so successive cycles share their knots; the swing starts at the first knot s after t_a;
* from t_a to knot s (a lead-in shorter than Δ) the jerk is given: the previous plan's, or
  0 (the arm keeps following its current trajectory up to the next knot, as in Fig. 9);
* per joint the variables θ̈_0..θ̈_M and θ_0, θ̇_0; θ̈ is linear between knots (the input is
  a piecewise-constant jerk), so θ_i, θ̇_i are linear in them (exact, condensed rows);
* the state at knot s pinned, the terminal (φ, ω) at knot M as an equality, and at every
  later knot Φ, Ω (tightened by the largest overshoot a segment can have, so they hold
  between knots too), Ψ and the jerk limit as inequalities; knots before s are free;
* cost Σ w_j (Δθ̈ / (Δ J_max))² Δ + w_a (θ̈ / Ψ_max)² Δ (smoothness and effort);
* optionally the joint torques, linearized about the previous plan with Pinocchio's RNEA
  derivatives, as inequality rows (`TorqueRows`), re-linearized a bounded number of times.

The matrix does not depend on τ or t_a: a new cycle only changes the bound vectors, OSQP
keeps its factorization, and its warm start begins from the previous solution, whose knots
sit at the same times. Only the torque rows change matrix values (`update(Ax=...)`).
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import osqp
import scipy.sparse as sp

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
from wambat.validate import finite_array, positive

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

# A solution of OSQP meets its constraints to about eps (no polishing, to keep re-solves
# cheap): the QP's bounds are pulled in by this fraction of each range so that the solution
# still lies inside the true ones.
SOLVER_MARGIN = 2e-3
# OSQP's initial step size: OSQP estimates the optimal rho of the swing QP at 1e-4..1e-3 (its
# cost is small next to its constraints); 1e-4 needed the fewest iterations cold and warm.
RHO = 1e-4
# OSQP tests for convergence every this many iterations (default 25): a warm re-solve often
# needs fewer, and a test costs about one iteration.
CHECK_EVERY = 5


class QPStatus(enum.Enum):
    """Why a swing QP did or did not give a solution."""

    SOLVED = "solved"
    INFEASIBLE = "infeasible"            # OSQP proved the constraints cannot all be met
    MAX_ITERATIONS = "max_iterations"    # OSQP stopped before converging
    TIME_LIMIT = "time_limit"            # OSQP ran out of its time budget
    SOLVER_ERROR = "solver_error"        # any other OSQP status
    HORIZON_TOO_SHORT = "horizon_too_short"  # no full knot interval before t*


@dataclass(frozen=True)
class SwingQPSettings:
    """Parameters of the swing QP."""

    control_period: float = 0.002     # [s] libbarrett's 500 Hz loop
    knot_periods: int = 10            # b: knots every b control periods (Δ = b · period)
    max_horizon: float = 0.6          # [s] longest remaining swing; fixes the QP's size
    jerk_weight: float = 1.0          # w_j of Σ (jerk / J_max)² Δ
    acceleration_weight: float = 0.1  # w_a of Σ (θ̈ / Ψ_max)² Δ
    eps: float = 1e-4                 # OSQP eps_abs = eps_rel
    max_iter: int = 4000              # OSQP iterations per solve
    time_limit: float = 0.0           # [s] OSQP time budget per solve (0: none)

    def __post_init__(self) -> None:
        positive("control_period", self.control_period)
        positive("max_horizon", self.max_horizon)
        positive("jerk_weight", self.jerk_weight)
        positive("eps", self.eps)
        if not self.acceleration_weight >= 0.0:
            raise InputError(f"acceleration_weight = {self.acceleration_weight!r} must be >= 0")
        if self.max_iter < 1:
            raise InputError(f"max_iter = {self.max_iter!r} must be >= 1")
        if not self.time_limit >= 0.0:
            raise InputError(f"time_limit = {self.time_limit!r} must be >= 0")
        if int(self.knot_periods) != self.knot_periods or self.knot_periods < 1:
            raise InputError(f"knot_periods = {self.knot_periods!r} must be an integer >= 1")

    @property
    def knot_spacing(self) -> float:
        """Δ [s]: time between knots, a multiple of the control period."""
        return self.knot_periods * self.control_period

    @property
    def intervals(self) -> int:
        """M: the fixed number of intervals of the QP."""
        return int(math.ceil(self.max_horizon / self.knot_spacing - 1e-9))


@dataclass(frozen=True)
class TorqueRows:
    """Joint torques linearized about a reference plan at the knots 0..M.

    tau: (M+1, 2) τ(x̄) [N m]; d_angle, d_velocity, d_acceleration: (M+1, 2, 2) ∂τ/∂(θ, θ̇, θ̈)
    (row: torque, column: joint); reference: (2, M+1, 3) the states x̄ linearized about;
    margin: (2,) [N m] by which the rows shrink the torque ranges (the excess between knots).
    """

    tau: np.ndarray
    d_angle: np.ndarray
    d_velocity: np.ndarray
    d_acceleration: np.ndarray
    reference: np.ndarray
    margin: np.ndarray


@dataclass(frozen=True)
class QPResult:
    """Outcome of one QP solve.

    knots: (K, n + 1, 3) (θ, θ̇, θ̈) at the knots s..M (t_a + h0, then every Δ up to t*),
    straight from OSQP; lead_in: h0 [s]; both meaningful only if solved.
    """

    status: QPStatus
    iterations: int     # OSQP iterations
    solve_time: float   # [s] OSQP's update (incl. any refactorization) + solve time
    knots: np.ndarray
    lead_in: float


def knot_grid(tau: float, spacing: float) -> tuple[int, float]:
    """(n, h0): n full intervals of length Δ end at t*, after a lead-in of h0 ∈ [0, Δ) [s]."""
    n = int(math.floor(tau / spacing + 1e-9))
    h0 = tau - n * spacing
    return n, (h0 if h0 > 1e-12 else 0.0)


def segment_margins(h: float, acceleration: float, jerk: float) -> tuple[float, float]:
    """How far θ and θ̇ can overshoot their knot values within one segment of length h [s].

    θ̈ is linear on a segment, so θ̇ peaks inside only where θ̈ crosses 0, at most J h²/8
    above the larger end value; θ peaks where θ̇ crosses 0, at most Ψ h²/8 + J h³/48 above
    (|θ̇| ≤ Ψ d + J d²/2 within d ≤ h/2 of the nearer end). Returns (angle, velocity).
    """
    return acceleration * h**2 / 8.0 + jerk * h**3 / 48.0, jerk * h**2 / 8.0


def lead_in(start: np.ndarray, jerk: np.ndarray, h0: float) -> np.ndarray:
    """(..., 3) state after h0 [s] of constant jerk (...) from start (..., 3) (θ, θ̇, θ̈)."""
    th, om, al = start[..., 0], start[..., 1], start[..., 2]
    return np.stack([th + om * h0 + al * h0**2 / 2 + jerk * h0**3 / 6,
                     om + al * h0 + jerk * h0**2 / 2, al + jerk * h0], axis=-1)


def _status(info: object) -> QPStatus:
    val = info.status_val
    if val == osqp.SolverStatus.OSQP_SOLVED:
        return QPStatus.SOLVED
    if val in (osqp.SolverStatus.OSQP_PRIMAL_INFEASIBLE,
               osqp.SolverStatus.OSQP_PRIMAL_INFEASIBLE_INACCURATE):
        return QPStatus.INFEASIBLE
    if val in (osqp.SolverStatus.OSQP_MAX_ITER_REACHED, osqp.SolverStatus.OSQP_SOLVED_INACCURATE):
        return QPStatus.MAX_ITERATIONS
    if val == osqp.SolverStatus.OSQP_TIME_LIMIT_REACHED:
        return QPStatus.TIME_LIMIT
    return QPStatus.SOLVER_ERROR


def _abs_max(pair: Sequence[float]) -> float:
    return max(abs(float(v)) for v in pair)


def condensed_maps(m: int, spacing: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Knot times t (M+1,) and the maps C_θ, C_θ̇ (M+1, M+1): θ_i = θ_0 + θ̇_0 t_i + C_θ[i] θ̈.

    With θ̈ linear on interval j (length L from t_j): θ̇_i gains L/2 (θ̈_j + θ̈_{j+1}) and θ_i
    gains ((t_i − t_j) L/2 − L²/6) θ̈_j + ((t_i − t_j) L/2 − L²/3) θ̈_{j+1} for every
    interval before knot i.
    """
    L = spacing
    t = np.arange(m + 1) * L
    before = np.arange(m)[None, :] < np.arange(m + 1)[:, None]   # (M+1, M)
    dt = t[:, None] - t[None, :-1]
    c_theta = np.zeros((m + 1, m + 1))
    c_theta[:, :-1] += np.where(before, dt * L / 2 - L**2 / 6, 0.0)
    c_theta[:, 1:] += np.where(before, dt * L / 2 - L**2 / 3, 0.0)
    half = np.where(before, L / 2, 0.0)
    c_omega = np.zeros((m + 1, m + 1))
    c_omega[:, :-1] += half
    c_omega[:, 1:] += half
    return t, c_theta, c_omega


class SwingQP:
    """One OSQP problem of fixed sparsity for K joints (K = 2 with torque rows).

    Variables per joint j: z[j] = (θ_0, θ̇_0, θ̈_0..θ̈_M). The range rows of θ_i and θ̇_i are
    dense lower triangles (condensed: ADMM needs far fewer iterations than on the sparse form
    with the states as variables and dynamics equalities; measured, see the docs).
    limits: K `JointLimits` (finite jerk ranges). with_torque: two torque rows per knot, set
    by `solve(..., torque=TorqueRows)`. Reuse one instance across cycles: every `solve`
    warm-starts from the previous solution.
    """

    def __init__(self, limits: Sequence[object], settings: SwingQPSettings | None = None,
                 with_torque: bool = False):
        self.settings = settings or SwingQPSettings()
        self.limits = tuple(limits)
        self.k = len(self.limits)
        if with_torque and self.k != 2:
            raise InputError(f"torque rows need 2 joints, got {self.k}")
        for j, lim in enumerate(self.limits):
            if not all(math.isfinite(float(v)) for v in lim.jerk):
                raise InputError(f"limits[{j}].jerk = {tuple(lim.jerk)} must be finite for the MPC")
        self.with_torque = with_torque
        self.m = self.settings.intervals
        self.spacing = self.settings.knot_spacing
        self.nj = self.m + 3                       # variables per joint
        self.n_var = self.k * self.nj
        self.times, c_theta, c_omega = condensed_maps(self.m, self.spacing)
        n1 = self.m + 1
        ones = np.ones((n1, 1))
        # rows of θ_i, θ̇_i, θ̈_i in the variables of one joint: (M+1, M+3) each
        self.row_maps = (np.hstack([ones, self.times[:, None], c_theta]),
                         np.hstack([0 * ones, ones, c_omega]),
                         np.hstack([0 * ones, 0 * ones, np.eye(n1)]))
        self._torque_key: object = None
        self._box = self._box_limits()
        self._build()

    # ------------------------------------------------------------------ structure
    def _dense(self, torque: TorqueRows | None) -> np.ndarray:
        """The constraint matrix as a dense array (rows: θ, θ̇, θ̈, jerk, torque)."""
        k, m, nj = self.k, self.m, self.nj
        n1 = m + 1
        a = np.zeros((self.n_con, self.n_var))
        jerk = np.hstack([np.zeros((m, 2)), np.eye(m, n1, 1) - np.eye(m, n1)])
        for j in range(k):
            cols = slice(j * nj, (j + 1) * nj)
            for comp in range(3):
                a[(comp * k + j) * n1:][:n1, cols] = self.row_maps[comp]
            a[self.rows_jerk.start + j * m:][:m, cols] = jerk
        if self.with_torque and torque is not None:
            r0 = self.rows_torque.start
            for q in range(2):
                for j in range(2):
                    block = sum(d[:, q, j, None] * rm for d, rm in
                                zip((torque.d_angle, torque.d_velocity, torque.d_acceleration),
                                    self.row_maps, strict=True))
                    a[r0 + q::2][:n1, j * nj:(j + 1) * nj] = block
        return a

    def _build(self) -> None:
        k, m = self.k, self.m
        n1 = m + 1
        self.rows_jerk = slice(3 * k * n1, 3 * k * n1 + k * m)
        self.rows_torque = slice(self.rows_jerk.stop,
                                 self.rows_jerk.stop + (2 * n1 if self.with_torque else 0))
        self.n_con = self.rows_torque.stop
        mask = self._dense(None) != 0
        if self.with_torque:   # both joints' θ_0, θ̇_0 and θ̈_0..θ̈_i for the torques at knot i
            pattern = np.hstack([np.ones((n1, 2), bool), np.tril(np.ones((n1, n1), bool))])
            mask[self.rows_torque] = np.repeat(np.tile(pattern, (1, 2)), 2, axis=0)
        for comp in range(2):  # keep structural zeros of the θ, θ̇ rows
            for j in range(k):
                mask[(comp * k + j) * n1:][:n1, j * self.nj:(j + 1) * self.nj] |= np.hstack(
                    [np.ones((n1, 2), bool), np.tril(np.ones((n1, n1), bool))])
        pattern = sp.csc_matrix(mask.astype(float))
        self._pat_cols = np.repeat(np.arange(self.n_var), np.diff(pattern.indptr))
        self._pat_rows = pattern.indices.copy()
        self._indptr = pattern.indptr.copy()
        self._l = np.zeros(self.n_con)
        self._u = np.zeros(self.n_con)
        s = self.settings
        self.solver = osqp.OSQP()
        self.solver.setup(self._cost(), np.zeros(self.n_var), self._matrix(self._dense(None)),
                          self._l, self._u, verbose=False, warm_starting=True, polishing=False,
                          rho=RHO, eps_abs=s.eps, eps_rel=s.eps, max_iter=s.max_iter,
                          check_termination=CHECK_EVERY,
                          **({"time_limit": s.time_limit} if s.time_limit > 0 else {}))

    def _matrix(self, dense: np.ndarray) -> sp.csc_matrix:
        return sp.csc_matrix((dense[self._pat_rows, self._pat_cols], self._pat_rows.copy(),
                              self._indptr.copy()), shape=dense.shape)

    def _cost(self) -> sp.csc_matrix:
        """Upper triangle of P: ½ zᵀPz = Σ w_j Δθ̈² / (Δ J²) + w_a Δ θ̈² / Ψ² per joint."""
        s, m, dt = self.settings, self.m, self.spacing
        blocks = []
        for lim in self.limits:
            cj = 2.0 * s.jerk_weight / (dt * _abs_max(lim.jerk) ** 2)
            ca = 2.0 * s.acceleration_weight * dt / _abs_max(lim.acceleration) ** 2
            diff = sp.eye(m, m + 1, 1) - sp.eye(m, m + 1)
            blocks += [sp.csc_matrix((2, 2)), cj * (diff.T @ diff) + ca * sp.eye(m + 1)]
        return sp.triu(sp.block_diag(blocks), format="csc")

    def _box_limits(self) -> dict[str, np.ndarray]:
        """(3, K) knot bounds (Φ, Ω tightened for the segments) and (K, 2) jerk bounds."""
        lo, hi, jerk = np.zeros((3, self.k)), np.zeros((3, self.k)), np.zeros((self.k, 2))
        for j, lim in enumerate(self.limits):
            m_angle, m_vel = segment_margins(self.spacing, _abs_max(lim.acceleration),
                                             _abs_max(lim.jerk))
            for comp, (a, b), extra in ((0, lim.angle, m_angle), (1, lim.velocity, m_vel),
                                        (2, lim.acceleration, 0.0)):
                pad = extra + SOLVER_MARGIN * (b - a)
                lo[comp, j], hi[comp, j] = a + pad, b - pad
            a, b = lim.jerk
            jerk[j] = a + SOLVER_MARGIN * (b - a), b - SOLVER_MARGIN * (b - a)
        return {"lo": lo, "hi": hi, "jerk": jerk}

    # ------------------------------------------------------------------ solve
    def solve(self, start: np.ndarray, angle_range: np.ndarray, velocity_range: np.ndarray,
              tau: float, start_jerk: np.ndarray | None = None,
              torque: TorqueRows | None = None, guess: np.ndarray | None = None) -> QPResult:
        """Solve for one swing, warm-started from the previous call's solution.

        start: (K, 3) (θ, θ̇, θ̈) at t_a; angle_range, velocity_range: (K, 2) allowed φ, ω at
        t* (lo = hi for the equality); tau: t* − t_a [s]; start_jerk: (K,) jerk of the
        lead-in to the first knot [rad/s³] (default 0); torque (with_torque only): the
        linearized rows (None leaves them unbounded); guess: (K, M+1) θ̈ at the knots to start
        OSQP's primal iterate from (e.g. the previous plan, exact where OSQP's own iterate is
        only eps-accurate), duals kept. Raises InputError if τ > max_horizon.
        """
        k, m = self.k, self.m
        n1 = m + 1
        n, h0 = knot_grid(tau, self.spacing)
        if n > m:
            raise InputError(f"tau = {tau!r} s exceeds the MPC's max_horizon = "
                             f"{m * self.spacing!r} s")
        if n < 1:
            return QPResult(QPStatus.HORIZON_TOO_SHORT, 0, 0.0, np.zeros((k, 0, 3)), h0)
        s = m - n                                   # the first knot after t_a
        jerk0 = np.zeros(k) if start_jerk is None else np.asarray(start_jerk, dtype=float)
        x_s = lead_in(np.asarray(start, dtype=float), jerk0, h0)     # (K, 3)
        lo = np.full((3, k, n1), -np.inf)          # rows θ, θ̇, θ̈ per joint and knot
        hi = np.full((3, k, n1), np.inf)
        lo[:, :, s + 1:] = self._box["lo"][:, :, None]
        hi[:, :, s + 1:] = self._box["hi"][:, :, None]
        for comp, rng in ((0, angle_range), (1, velocity_range)):
            rng = np.asarray(rng, dtype=float)
            exact = rng[:, 0] == rng[:, 1]          # an equality is not tightened
            lo[comp, :, m] = np.where(exact, rng[:, 0], np.maximum(lo[comp, :, m], rng[:, 0]))
            hi[comp, :, m] = np.where(exact, rng[:, 1], np.minimum(hi[comp, :, m], rng[:, 1]))
        # knots up to s are pinned to the lead-in cubic (extended backwards before t_a): all
        # equalities, so a cycle that moves s only turns one knot's rows into equalities
        rel = (np.arange(s + 1) - s) * self.spacing + h0            # knot times after t_a
        pinned = lead_in(np.asarray(start, dtype=float)[:, None, :], jerk0[:, None], rel)
        lo[:, :, : s + 1] = hi[:, :, : s + 1] = np.moveaxis(pinned, -1, 0)
        l, u = self._l, self._u
        l[: 3 * k * n1] = lo.reshape(-1)
        u[: 3 * k * n1] = hi.reshape(-1)
        jlo = np.repeat(self._box["jerk"][:, :1] * self.spacing, m, axis=1)
        jhi = np.repeat(self._box["jerk"][:, 1:] * self.spacing, m, axis=1)
        head = (jerk0 * self.spacing)[:, None]                       # the pinned intervals
        jlo[:, :s] = np.minimum(jlo[:, :s], head)
        jhi[:, :s] = np.maximum(jhi[:, :s], head)
        l[self.rows_jerk] = jlo.reshape(-1)
        u[self.rows_jerk] = jhi.reshape(-1)
        if self.with_torque:
            tlo = np.full((n1, 2), -np.inf)
            thi = np.full((n1, 2), np.inf)
            if torque is not None:
                # τ ≈ τ̄ + D (x − x̄) ∈ [τ_lo, τ_hi]  ⇔  D x ∈ [τ_lo − τ̄ + D x̄, τ_hi − τ̄ + D x̄]
                d = np.stack([torque.d_angle, torque.d_velocity, torque.d_acceleration], axis=2)
                const = torque.tau - np.einsum("nqcj,jnc->nq", d, torque.reference)
                t_lo = np.array([lim.torque[0] for lim in self.limits]) + torque.margin
                t_hi = np.array([lim.torque[1] for lim in self.limits]) - torque.margin
                tlo[s + 1:] = (t_lo - const)[s + 1:]
                thi[s + 1:] = (t_hi - const)[s + 1:]
            l[self.rows_torque] = tlo.reshape(-1)
            u[self.rows_torque] = thi.reshape(-1)
        update = {"l": l, "u": u}
        if self.with_torque and torque is not self._torque_key:
            self._torque_key = torque
            update["Ax"] = self._matrix(self._dense(torque)).data
        self.solver.update(**update)
        if guess is not None:
            guess = np.asarray(guess, dtype=float)
            omega0 = x_s[:, 1] - guess @ self.row_maps[1][s, 2:]
            theta0 = x_s[:, 0] - omega0 * self.times[s] - guess @ self.row_maps[0][s, 2:]
            self.solver.warm_start(x=np.concatenate([theta0[:, None], omega0[:, None], guess],
                                                    axis=1).reshape(-1))
        res = self.solver.solve(raise_error=False)
        status = _status(res.info)
        elapsed = float(res.info.solve_time + res.info.update_time)
        if status is not QPStatus.SOLVED:
            return QPResult(status, int(res.info.iter), elapsed, np.zeros((k, 0, 3)), h0)
        z = np.asarray(res.x).reshape(k, self.nj)
        knots = np.stack([z @ rm.T for rm in self.row_maps], axis=-1)   # (K, M+1, 3)
        return QPResult(status, int(res.info.iter), elapsed, knots[:, s:].copy(), h0)

    def knot_offsets(self, tau: float) -> np.ndarray:
        """(M+1,) time of each knot after t_a [s] (knots before the first one: 0)."""
        n, h0 = knot_grid(tau, self.spacing)
        rel = (np.arange(self.m + 1) - (self.m - n)) * self.spacing + h0
        return np.maximum(rel, 0.0)

    def reset(self) -> None:
        """Forget the previous solution: the next `solve` starts cold (from zero)."""
        self.solver.warm_start(x=np.zeros(self.n_var), y=np.zeros(self.n_con))


def swing_lengths(tau: float, spacing: float) -> np.ndarray:
    """(n',) segment lengths of the swing from t_a: the lead-in h0 (if > 0), then n × Δ."""
    n, h0 = knot_grid(tau, spacing)
    full = np.full(n, spacing)
    return np.concatenate([[h0], full]) if h0 > 0 else full


# ---------------------------------------------------------------------- the trajectory


@dataclass(frozen=True)
class JerkSpline:
    """A joint trajectory with piecewise-constant jerk: θ̈ linear between knots.

    times: (n + 1,) knot times from t_a [s], 0 .. duration; knots: batch + (n + 1, 3)
    (θ, θ̇, θ̈) at them [rad, rad/s, rad/s²] (NaN where planning failed); ok, reason: batch
    (`Violation` flags of the limits it was planned under, checked exactly on every segment).
    """

    times: np.ndarray
    knots: np.ndarray
    ok: np.ndarray
    reason: np.ndarray
    status: np.ndarray | None = None   # batch of `QPStatus` values (str), where known

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    @property
    def jerks(self) -> np.ndarray:
        """batch + (n,) jerk of each segment [rad/s³]."""
        return np.diff(self.knots[..., 2], axis=-1) / np.diff(self.times)

    def _gather(self, values: np.ndarray, s: np.ndarray | float
                ) -> tuple[np.ndarray, np.ndarray]:
        """values (batch + (n,)) per segment at times s, and the time into the segment.

        s: shared times (m,) or scalar -> batch + s.shape; or per-element times of shape
        batch + (m,) (as the dense validator's refinement passes) -> batch + (m,).
        """
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.duration)
        seg = np.clip(np.searchsorted(self.times, s, side="right") - 1, 0, len(self.times) - 2)
        batch = values.shape[:-1]
        if batch and s.ndim == len(batch) + 1 and s.shape[:-1] == batch:
            return np.take_along_axis(values, seg, axis=-1), s - self.times[seg]
        return values[..., seg], s - self.times[seg]

    def sample(self, s: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(angle, velocity, acceleration) at times s [s] from t_a (see `_gather` for shapes)."""
        seg_values = np.concatenate([self.knots[..., :-1, :], self.jerks[..., None]], axis=-1)
        flat = np.moveaxis(seg_values, -1, 0)                  # (4,) + batch + (n,)
        if flat.ndim == 2:
            gathered, d = self._gather(flat, s)                # shared times: one gather
        else:
            parts = [self._gather(v, s) for v in flat]
            gathered, d = np.stack([p[0] for p in parts]), parts[0][1]
        th, om, al, j = gathered
        return (th + om * d + al * d**2 / 2 + j * d**3 / 6, om + al * d + j * d**2 / 2,
                al + j * d)

    def jerk(self, s: np.ndarray | float) -> np.ndarray:
        """The jerk at times s [rad/s³] (right-continuous; shapes as `sample`)."""
        return self._gather(self.jerks, s)[0]


def integrate(start: np.ndarray, alpha: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """(..., n + 1, 3) knots from start (..., 3) and θ̈ at the knots (..., n + 1), exactly."""
    a0, a1 = alpha[..., :-1], alpha[..., 1:]
    d_omega = lengths * (a0 + a1) / 2
    omega = start[..., 1:2] + np.concatenate([np.zeros_like(a0[..., :1]),
                                              np.cumsum(d_omega, axis=-1)], axis=-1)
    d_theta = lengths * omega[..., :-1] + lengths**2 * (a0 / 3 + a1 / 6)
    theta = start[..., :1] + np.concatenate([np.zeros_like(a0[..., :1]),
                                             np.cumsum(d_theta, axis=-1)], axis=-1)
    return np.stack([theta, omega, alpha], axis=-1)


def correct_terminal(start: np.ndarray, alpha: np.ndarray, lengths: np.ndarray,
                     angle: np.ndarray | float, velocity: np.ndarray | float,
                     fixed: int = 1) -> np.ndarray:
    """θ̈ (..., n + 1) changed so that the swing lands exactly on (φ, ω) at the end.

    OSQP meets the terminal equalities only to about eps; the terminal (θ, θ̇) are linear in
    θ̈ (the weights of `condensed_maps` for the last knot), so two equations fix them. The
    change is the least-norm change of the segments' jerks that also keeps the terminal θ̈
    (so the jerk and acceleration limits keep their margins), and it keeps the first `fixed`
    values of θ̈ (at t_a, and after a lead-in).
    """
    t = np.concatenate([[0.0], np.cumsum(lengths)])
    tau = t[-1]
    g = np.zeros((3, len(t)))
    g[1, :-1] += lengths / 2
    g[1, 1:] += lengths / 2
    g[0, :-1] += (tau - t[:-1]) * lengths / 2 - lengths**2 / 6
    g[0, 1:] += (tau - t[:-1]) * lengths / 2 - lengths**2 / 3
    g[2, -1] = 1.0
    # θ̈_i += Σ_{k < i} δ_k for i ≥ fixed: δ_k is the change of θ̈ across segment k ≥ fixed − 1
    cum = np.tril(np.ones((len(t), len(t) - 1)), -1)[:, fixed - 1:]
    cum[:fixed] = 0.0
    g = (g @ cum) * lengths[fixed - 1:]                   # per unit jerk change
    end = integrate(start, alpha, lengths)[..., -1, :2]
    target = np.stack(np.broadcast_arrays(angle, velocity), axis=-1)
    residual = np.concatenate([target - end, np.zeros(end.shape[:-1] + (1,))], axis=-1)
    step = np.linalg.solve(g @ g.T, residual[..., None])[..., 0] @ g          # jerk changes
    return np.array(alpha, dtype=float) + (step * lengths[fixed - 1:]) @ cum.T


def swing_knots(start: np.ndarray, res: QPResult, spacing: float,
                terminal: tuple[np.ndarray, np.ndarray] | None = None
                ) -> tuple[np.ndarray, np.ndarray]:
    """The swing from t_a as (knots (K, n' + 1, 3), lengths (n',)) from a solved QP.

    start: (K, 3); the lead-in (if h0 > 0) becomes the first segment; θ, θ̇ are integrated
    exactly from the start and θ̈, then corrected onto terminal = (φ (K,), ω (K,)) if given.
    """
    n = res.knots.shape[1] - 1
    alpha = res.knots[:, :, 2]
    lengths = np.full(n, spacing)
    fixed = 1
    if res.lead_in > 0:
        alpha = np.concatenate([start[:, 2:3], alpha], axis=1)
        lengths = np.concatenate([[res.lead_in], lengths])
        fixed = 2
    if terminal is not None:
        alpha = correct_terminal(start, alpha, lengths, terminal[0], terminal[1], fixed)
    return integrate(start, alpha, lengths), lengths


def spline_violations(spline_knots: np.ndarray, lengths: np.ndarray, limits: object,
                      tol: float = 1e-9) -> np.ndarray:
    """batch: exact `Violation` flags of a jerk spline against one joint's limits.

    limits: one `JointLimits`, or a sequence of them along the first batch axis (one per
    joint). Acceleration is linear on a segment (extremes at knots), velocity peaks where
    θ̈ = 0, the angle where θ̇ = 0 (roots of a quadratic); all inside each segment, closed form.
    """
    x = spline_knots
    th, om, al = x[..., :-1, 0], x[..., :-1, 1], x[..., :-1, 2]
    j = np.diff(x[..., 2], axis=-1) / lengths
    h = lengths
    cand_v = [x[..., 1]]
    with np.errstate(divide="ignore", invalid="ignore"):
        tv = np.where(j != 0, -al / j, -1.0)
        inside = (tv > 0) & (tv < h)
        cand_v.append(np.where(inside, om + al * tv + j * tv**2 / 2, om))
        # θ̇(d) = om + al d + j d²/2 = 0
        disc = al**2 - 2 * j * om
        sq = np.sqrt(np.maximum(disc, 0.0))
        roots = []
        for sign in (1.0, -1.0):
            r = np.where(j != 0, (-al + sign * sq) / j, np.where(al != 0, -om / al, -1.0))
            roots.append(np.where(disc >= 0, r, -1.0))
    cand_a = [x[..., 0]]
    for r in roots:
        ins = (r > 0) & (r < h)
        cand_a.append(np.where(ins, th + om * r + al * r**2 / 2 + j * r**3 / 6, th))
    reason = np.zeros(x.shape[:-2], dtype=np.int64)
    per_joint = isinstance(limits, Sequence)
    extra = (1,) * (x.ndim - 3)                      # broadcast one joint's bounds

    def bounds(name: str) -> tuple[np.ndarray, np.ndarray]:
        if not per_joint:
            return getattr(limits, name)
        pairs = np.array([getattr(lim, name) for lim in limits], dtype=float)
        return (pairs[:, 0].reshape((-1,) + extra + (1,)),
                pairs[:, 1].reshape((-1,) + extra + (1,)))

    for flag, values, (lo, hi) in ((Violation.ANGLE, cand_a, bounds("angle")),
                                   (Violation.VELOCITY, cand_v, bounds("velocity")),
                                   (Violation.ACCELERATION, [x[..., 2]], bounds("acceleration")),
                                   (Violation.JERK, [j], bounds("jerk"))):
        bad = np.zeros(reason.shape, dtype=bool)
        for v in values:
            bad |= np.any((v < lo - tol) | (v > hi + tol), axis=-1)
        reason |= np.where(bad, int(flag), 0)
    return reason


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
        if res.status is not QPStatus.SOLVED:
            return res.status, None, None
        end = res.knots[0, -1]
        phi = angle[0] if angle[0] == angle[1] else end[0]
        omega = velocity[0] if velocity[0] == velocity[1] else end[1]
        knots, lengths = swing_knots(start[None], res, qp.spacing,
                                     (np.array([phi]), np.array([omega])))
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
        if kn is None or spline_violations(kn, lengths, limits) != 0:
            return None
        return kn[-1, :2]

    def _reachable(self, start: StartState, tau: float, limits: JointLimits,
                   fixed: np.ndarray | float, fixed_is_angle: bool) -> IntervalUnion:
        phi_a, omega_a, psi_a, tau = validate_problem(start, tau, limits)
        qp = self.qp(limits)
        fixed = np.asarray(fixed, dtype=float)
        arrays = np.broadcast_arrays(phi_a, omega_a, psi_a, fixed)
        shape = arrays[0].shape
        flat = [a.reshape(-1) for a in arrays]
        lo = np.full(len(flat[0]), np.nan)
        hi = np.full(len(flat[0]), np.nan)
        free_range = tuple(limits.velocity if fixed_is_angle else limits.angle)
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
    final trajectory, or None.
    """

    status: MpcStatus
    trajectory: JerkSpline | None
    iterations: int
    qp_solves: int
    solve_time: float
    torque: object | None


class ArmMpc:
    """The swing QP for both joints, optionally with the torque limits (SQP-like).

    arm: `wambat.arm.Arm` (dynamics and `.limits`); limits: override the two JointLimits.
    Each `plan` warm-starts OSQP from the previous plan, and linearizes the torques about the
    previous plan (sampled `elapsed` later) when the start lies on it, else about the
    kinematic solution; then up to `sqp_iterations` times: solve, measure the exact torques
    every `check_step` s (`check_torque` with `torque_method`: "closed_form", equal to
    Pinocchio's RNEA to 1e-9 N m, or "rnea" itself), shrink the rows' ranges by the excess
    found between knots, re-linearize about the new solution. "The previous plan" is the last
    one returned SOLVED (the one the arm follows; others are dropped by the planner).
    """

    def __init__(self, arm: object, settings: SwingQPSettings | None = None,
                 limits: Sequence[object] | None = None, torque_limits: bool = True,
                 sqp_iterations: int = 5, torque_tolerance: float = 1e-3,
                 check_step: float = 5e-4, torque_method: str = "closed_form"):
        from wambat.trajectory import torque as torque_mod

        self._torque = torque_mod
        self.arm = arm
        self.limits = tuple(arm.limits if limits is None else limits)
        for j, lim in enumerate(self.limits):
            validate_limits(lim, f"limits[{j}]")
        if int(sqp_iterations) != sqp_iterations or sqp_iterations < 1:
            raise InputError(f"sqp_iterations = {sqp_iterations!r} must be an integer >= 1")
        self.settings = settings or SwingQPSettings()
        self.torque_limits = torque_limits
        self.sqp_iterations = int(sqp_iterations)
        self.torque_tolerance = positive("torque_tolerance", torque_tolerance)
        self.check_step = positive("check_step", check_step)
        if torque_method not in torque_mod.METHODS:
            raise InputError(f"torque_method = {torque_method!r} is unknown; valid: "
                             f"{', '.join(torque_mod.METHODS)}")
        self.torque_method = torque_method
        self.qp = SwingQP(self.limits, self.settings, with_torque=torque_limits)
        self._previous: JerkSpline | None = None
        self._margin = np.zeros(2)

    def reset(self) -> None:
        """Forget the previous plan (the next one starts cold)."""
        self._previous = None
        self._margin = np.zeros(2)
        self.qp.reset()

    def _linearize(self, ref: np.ndarray, margin: np.ndarray) -> TorqueRows:
        tau, dq, dv, da = self._torque.rnea_linearization(self.arm, ref[:, :, 0].T,
                                                          ref[:, :, 1].T, ref[:, :, 2].T)
        return TorqueRows(tau, dq, dv, da, ref, margin.copy())

    def _guess(self, prev: JerkSpline, start: np.ndarray, start_jerk: np.ndarray,
               terminal: np.ndarray, tau: float, shift: float) -> np.ndarray:
        """(2, M+1) θ̈ at the knots: the previous plan, moved onto the new terminal state.

        The previous plan's θ̈ at the new knots, changed by the least-norm jerk change that
        reaches the (new) (φ_k, ω_k) exactly: a primal start that meets the equalities.
        """
        qp = self.qp
        rel = qp.knot_offsets(tau)
        alpha = np.stack(prev.sample(rel + shift), axis=-1)[:, :, 2]     # (2, M+1)
        n, h0 = knot_grid(tau, qp.spacing)
        s = qp.m - n
        swing = alpha[:, s:]
        lengths = np.full(n, qp.spacing)
        fixed = 1
        if h0 > 0:
            swing = np.concatenate([start[:, 2:3], swing], axis=1)
            lengths = np.concatenate([[h0], lengths])
            fixed = 2
        swing[:, fixed - 1] = lead_in(start, start_jerk, h0)[:, 2]
        swing = correct_terminal(start, swing, lengths, terminal[:, 0], terminal[:, 1], fixed)
        alpha[:, s:] = swing[:, fixed - 1:]
        alpha[:, :s] = lead_in(start[:, None, :], start_jerk[:, None],
                               (np.arange(s) - s) * qp.spacing + h0)[..., 2]
        return alpha

    def _reference(self, traj: JerkSpline, tau: float, shift: float) -> np.ndarray:
        """(2, M+1, 3) states of `traj` at the QP's knots; `traj` starts `shift` s earlier."""
        return np.stack(traj.sample(self.qp.knot_offsets(tau) + shift), axis=-1)

    def plan(self, start: np.ndarray, terminal: np.ndarray, tau: float,
             start_jerk: np.ndarray | None = None, elapsed: float | None = None) -> ArmPlan:
        """Plan both joints from start (2, 3) (φ_a, ω_a, ψ_a per joint) to terminal (2, 2)
        (φ_k, ω_k per joint) at t* = t_a + tau [s]. Bad input raises InputError.

        elapsed [s]: time from the previous plan's t_a to this t_a (default: the change of τ,
        i.e. t* kept); start_jerk (2,): jerk of the lead-in to the first knot (default: the
        previous plan's jerk at t_a when the start lies on it, else 0).
        """
        start = finite_array("start", start, shape=(2, 3))
        terminal = finite_array("terminal", terminal, shape=(2, 2))
        for j, lim in enumerate(self.limits):
            validate_problem(StartState(*start[j]), tau, lim, Terminal(*terminal[j]))
        tau = float(tau)
        prev = self._previous
        if elapsed is not None:
            shift = positive("elapsed", elapsed)
        else:
            shift = prev.duration - tau if prev is not None else 0.0
        on_previous = (prev is not None and 0.0 <= shift <= prev.duration and np.allclose(
            np.stack(prev.sample(shift), axis=-1), start, rtol=0.0, atol=1e-9))
        if start_jerk is None:
            start_jerk = prev.jerk(shift) if on_previous else np.zeros(2)
        start_jerk = finite_array("start_jerk", start_jerk, shape=(2,))
        angle = np.repeat(terminal[:, :1], 2, axis=1)
        velocity = np.repeat(terminal[:, 1:], 2, axis=1)
        # the excess found between knots in the previous cycle is kept as the rows' margin
        margin = self._margin.copy() if on_previous else np.zeros(2)
        rows = None
        guess = None
        if on_previous:
            guess = self._guess(prev, start, start_jerk, terminal, tau, shift)
        if self.torque_limits and on_previous:
            rows = self._linearize(self._reference(prev, tau, shift), margin)
        iterations, solves, osqp_time = 0, 0, 0.0
        best: tuple | None = None
        failure = MpcStatus.SOLVER_ERROR
        for _ in range(self.sqp_iterations + 1):
            res = self.qp.solve(start, angle, velocity, tau, start_jerk, torque=rows, guess=guess)
            guess = None
            iterations += res.iterations
            solves += 1
            osqp_time += res.solve_time
            if res.status is not QPStatus.SOLVED:
                failure = (MpcStatus.INFEASIBLE if res.status is QPStatus.HORIZON_TOO_SHORT
                           else MpcStatus(res.status.value))
                break
            knots, lengths = swing_knots(start, res, self.qp.spacing,
                                         (terminal[:, 0], terminal[:, 1]))
            reason = spline_violations(knots, lengths, self.limits)
            traj = JerkSpline(np.concatenate([[0.0], np.cumsum(lengths)]), knots,
                              reason == 0, reason)
            check = self._torque.check_torque(self.arm, traj, tau, self.check_step,
                                              self.limits, self.torque_method,
                                              tol=self.torque_tolerance)
            best = (traj, check)
            if check.ok or not self.torque_limits:
                break
            if rows is not None:  # the rows held at the knots; the rest is between them
                margin = margin + np.maximum(check.excess, 0.0)
            rows = self._linearize(self._reference(traj, tau, 0.0), margin)
        if best is None:
            return ArmPlan(failure, None, iterations, solves, osqp_time, None)
        traj, check = best
        if not np.all(traj.ok):
            status = MpcStatus.LIMIT_VIOLATION
        elif self.torque_limits and not check.ok:
            status = MpcStatus.TORQUE_LIMIT
        else:
            status = MpcStatus.SOLVED
        if status is MpcStatus.SOLVED:   # the plan the arm will follow
            self._previous = traj
            self._margin = margin
        return ArmPlan(status, traj, iterations, solves, osqp_time, check)
