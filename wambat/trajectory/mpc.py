"""Model-predictive swing generator: a QP over the remaining swing, solved with OSQP.

Section 5.3 of Jia, Gardner, Mu (IJRR 2019) replans the joint trajectories every camera
frame (Fig. 9): from the state (φ_a, ω_a, ψ_a) at t_a the arm must reach the batting state
(φ_k, ω_k) at t* = t_a + τ within the ranges (60). The paper interpolates with the quartic
(59) and checks it with (61)-(64); this module optimizes the whole remaining swing instead.
The QP as built (details and measurements in docs/trajectory-dynamics.md):

* knots i = 0..M; the last n sit at t* − (M − i) Δ, Δ = b control periods (b = 5: 10 ms),
  so successive cycles share them; the first used interval, from t_a, is shorter (its
  length is a matrix value); unused leading intervals have length 0;
* per joint and knot the state (θ, θ̇, θ̈), with θ̈ linear between knots: the input is the
  piecewise-constant jerk (θ̈_{i+1} − θ̈_i) / h_i; the dynamics rows are exact for it;
* the start state pinned at the first used knot, the terminal (φ, ω) at knot M as an
  equality, and at every later knot Φ, Ω (tightened by the largest overshoot a segment can
  have, so they hold between knots too), Ψ and the jerk limit as inequalities;
* cost Σ w_j (Δθ̈ / (Δ J_max))² Δ + w_a (θ̈ / Ψ_max)² Δ (smoothness and effort);
* optionally the joint torques, linearized about the previous plan with Pinocchio's RNEA
  derivatives, as inequality rows (`TorqueRows`), re-linearized a bounded number of times.

One OSQP problem of fixed sparsity is kept: each cycle updates the bound vectors and, when
the interval lengths or the torque rows change, the matrix values (`update(Ax=...)`); OSQP's
warm start begins from the previous solution, whose knots sit at the same times before t*.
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
from wambat.validate import positive

__all__ = [
    "QPResult",
    "QPStatus",
    "SwingQP",
    "SwingQPSettings",
    "TorqueRows",
    "interval_lengths",
    "segment_margins",
]

# A solution of OSQP meets its constraints to about eps (no polishing, to keep re-solves
# cheap): the QP's bounds are pulled in by this fraction of each range so that the solution
# still lies inside the true ones.
SOLVER_MARGIN = 1e-4
# OSQP's step size: the measured optimal rho of the swing QP is 1e-4..1e-3 (its cost is small
# next to its constraints); starting there saves most of the adaptive-rho iterations.
RHO = 1e-3


class QPStatus(enum.Enum):
    """Why a swing QP did or did not give a solution."""

    SOLVED = "solved"
    INFEASIBLE = "infeasible"            # OSQP proved the constraints cannot all be met
    MAX_ITERATIONS = "max_iterations"    # OSQP stopped before converging
    SOLVER_ERROR = "solver_error"        # any other OSQP status


@dataclass(frozen=True)
class SwingQPSettings:
    """Parameters of the swing QP."""

    control_period: float = 0.002     # [s] libbarrett's 500 Hz loop
    knot_periods: int = 5             # b: knots every b control periods (Δ = b · period)
    max_horizon: float = 0.6          # [s] longest remaining swing; fixes the QP's size
    jerk_weight: float = 1.0          # w_j of Σ (jerk / J_max)² Δ
    acceleration_weight: float = 0.1  # w_a of Σ (θ̈ / Ψ_max)² Δ
    eps: float = 1e-6                 # OSQP eps_abs = eps_rel
    max_iter: int = 4000              # OSQP iterations per solve

    def __post_init__(self) -> None:
        positive("control_period", self.control_period)
        positive("max_horizon", self.max_horizon)
        positive("jerk_weight", self.jerk_weight)
        positive("eps", self.eps)
        if not self.acceleration_weight >= 0.0:
            raise InputError(f"acceleration_weight = {self.acceleration_weight!r} must be >= 0")
        if self.max_iter < 1:
            raise InputError(f"max_iter = {self.max_iter!r} must be >= 1")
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
    (row: torque, column: joint); reference: (2, M+1, 3) the states x̄ linearized about.
    """

    tau: np.ndarray
    d_angle: np.ndarray
    d_velocity: np.ndarray
    d_acceleration: np.ndarray
    reference: np.ndarray


@dataclass(frozen=True)
class QPResult:
    """Outcome of one QP solve.

    knots: (K, n + 1, 3) (θ, θ̇, θ̈) at the used knots (t_a, then t* − (n − 1) Δ .. t*),
    straight from OSQP; lengths: (n,) their interval lengths [s]; both empty unless solved.
    """

    status: QPStatus
    iterations: int     # OSQP iterations
    solve_time: float   # [s] OSQP's update (incl. refactorization) + solve time
    knots: np.ndarray
    lengths: np.ndarray


def interval_lengths(tau: float, spacing: float, m: int) -> np.ndarray:
    """(m,) interval lengths [s]: zeros, one interval of (0, Δ], then Δ; they sum to τ.

    Raises InputError when τ needs more than m intervals.
    """
    n = max(1, int(math.ceil(tau / spacing - 1e-9)))  # intervals actually used
    if n > m:
        raise InputError(f"tau = {tau!r} s exceeds the MPC's max_horizon = {m * spacing!r} s")
    lengths = np.zeros(m)
    lengths[m - n + 1:] = spacing
    lengths[m - n] = tau - (n - 1) * spacing
    return lengths


def segment_margins(h: float, acceleration: float, jerk: float) -> tuple[float, float]:
    """How far θ and θ̇ can overshoot their knot values within one segment of length h [s].

    θ̈ is linear on a segment, so θ̇ peaks inside only where θ̈ crosses 0, at most J h²/8
    above the larger end value; θ peaks where θ̇ crosses 0, at most Ψ h²/8 + J h³/48 above
    (|θ̇| ≤ Ψ d + J d²/2 within d ≤ h/2 of the nearer end). Returns (angle, velocity).
    """
    return acceleration * h**2 / 8.0 + jerk * h**3 / 48.0, jerk * h**2 / 8.0


def _status(info: object) -> QPStatus:
    val = info.status_val
    if val == osqp.SolverStatus.OSQP_SOLVED:
        return QPStatus.SOLVED
    if val in (osqp.SolverStatus.OSQP_PRIMAL_INFEASIBLE,
               osqp.SolverStatus.OSQP_PRIMAL_INFEASIBLE_INACCURATE):
        return QPStatus.INFEASIBLE
    if val in (osqp.SolverStatus.OSQP_MAX_ITER_REACHED, osqp.SolverStatus.OSQP_SOLVED_INACCURATE):
        return QPStatus.MAX_ITERATIONS
    return QPStatus.SOLVER_ERROR


def _abs_max(pair: Sequence[float]) -> float:
    return max(abs(float(v)) for v in pair)


class SwingQP:
    """One OSQP problem of fixed sparsity for K joints (K = 2 with torque rows).

    Variables: θ̈ at the knots 0..M of each joint (z[j (M+1) + i]); θ and θ̇ at the knots are
    affine in them (exact for θ̈ linear between knots), so their range rows are dense lower
    triangles — condensed, because ADMM converges in hundreds rather than thousands of
    iterations on it (measured; see the docs). limits: K `JointLimits` (finite jerk ranges).
    with_torque: two torque rows per knot, set by `solve(..., torque=TorqueRows)`. Reuse one
    instance across cycles: every `solve` warm-starts from the previous solution.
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
        self.n_var = self.k * (self.m + 1)
        self._lengths = np.full(self.m, self.spacing)
        self._torque_key: object = None
        self._box = self._box_limits()
        self._build()

    # ------------------------------------------------------------------ structure
    def _blocks(self, lengths: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Knot times t (M+1,) and the maps C_θ, C_θ̇ (M+1, M+1): θ_i = θ_a + θ̇_a t_i + C_θ[i] θ̈.

        With θ̈ linear on interval j (length L_j from t_j): θ̇_i gains L_j/2 (θ̈_j + θ̈_{j+1}) and
        θ_i gains ((t_i − t_j) L_j/2 − L_j²/6) θ̈_j + ((t_i − t_j) L_j/2 − L_j²/3) θ̈_{j+1}
        for every interval before knot i.
        """
        m = self.m
        t = np.concatenate([[0.0], np.cumsum(lengths)])
        i = np.arange(m + 1)[:, None]
        j = np.arange(m)[None, :]
        before = j < i                                     # (M+1, M) interval j ends by knot i
        dt = t[:, None] - t[None, :-1]                     # t_i − t_j
        w_left = np.where(before, dt * lengths / 2 - lengths**2 / 6, 0.0)
        w_right = np.where(before, dt * lengths / 2 - lengths**2 / 3, 0.0)
        c_theta = np.zeros((m + 1, m + 1))
        c_theta[:, :-1] += w_left
        c_theta[:, 1:] += w_right
        half = np.where(before, lengths / 2, 0.0)
        c_omega = np.zeros((m + 1, m + 1))
        c_omega[:, :-1] += half
        c_omega[:, 1:] += half
        return t, c_theta, c_omega

    def _dense(self, lengths: np.ndarray, torque: TorqueRows | None) -> np.ndarray:
        """The constraint matrix as a dense array (rows: θ, θ̇, θ̈, jerk, torque)."""
        k, m = self.k, self.m
        _, c_theta, c_omega = self._blocks(lengths)
        n1 = m + 1
        a = np.zeros((self.n_con, self.n_var))
        diff = np.eye(m, n1, 1) - np.eye(m, n1)             # θ̈_{i+1} − θ̈_i
        for j in range(k):
            cols = slice(j * n1, (j + 1) * n1)
            a[self.rows_angle.start + j * n1:][:n1, cols] = c_theta
            a[self.rows_velocity.start + j * n1:][:n1, cols] = c_omega
            a[self.rows_acceleration.start + j * n1:][:n1, cols] = np.eye(n1)
            a[self.rows_jerk.start + j * m:][:m, cols] = diff
        if self.with_torque and torque is not None:
            for q in range(2):
                for j in range(2):
                    block = (torque.d_angle[:, q, j, None] * c_theta
                             + torque.d_velocity[:, q, j, None] * c_omega
                             + np.diag(torque.d_acceleration[:, q, j]))
                    a[self.rows_torque.start + q::2][:n1, j * n1:(j + 1) * n1] = block
        return a

    def _build(self) -> None:
        k, m = self.k, self.m
        n1 = m + 1
        r = 0
        self.rows_angle = slice(r, r + k * n1)
        r += k * n1
        self.rows_velocity = slice(r, r + k * n1)
        r += k * n1
        self.rows_acceleration = slice(r, r + k * n1)
        r += k * n1
        self.rows_jerk = slice(r, r + k * m)
        r += k * m
        self.rows_torque = slice(r, r + (2 * n1 if self.with_torque else 0))
        self.n_con = self.rows_torque.stop
        # sparsity: lower triangles for θ, θ̇ (and both joints' torque rows), as built by _dense
        mask = np.zeros((self.n_con, self.n_var), dtype=bool)
        tri = np.tril(np.ones((n1, n1), dtype=bool))
        for j in range(k):
            cols = slice(j * n1, (j + 1) * n1)
            mask[self.rows_angle.start + j * n1:][:n1, cols] = tri
            mask[self.rows_velocity.start + j * n1:][:n1, cols] = tri
            mask[self.rows_acceleration.start + j * n1:][:n1, cols] = np.eye(n1, dtype=bool)
            mask[self.rows_jerk.start + j * m:][:m, cols] = (np.eye(m, n1, 1) + np.eye(m, n1)) > 0
        if self.with_torque:
            for q in range(2):
                mask[self.rows_torque.start + q::2][:n1] = np.tile(tri, (1, 2))
        pattern = sp.csc_matrix(mask.astype(float))
        self._pat_cols = np.repeat(np.arange(self.n_var), np.diff(pattern.indptr))
        self._pat_rows = pattern.indices.copy()
        self._indptr = pattern.indptr.copy()
        a = self._matrix(self._dense(self._lengths, None))
        self._l = np.zeros(self.n_con)
        self._u = np.zeros(self.n_con)
        s = self.settings
        self.solver = osqp.OSQP()
        self.solver.setup(self._cost(), np.zeros(self.n_var), a, self._l, self._u,
                          verbose=False, warm_starting=True, polishing=False, rho=RHO,
                          eps_abs=s.eps, eps_rel=s.eps, max_iter=s.max_iter)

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
            blocks.append(cj * (diff.T @ diff) + ca * sp.eye(m + 1))
        return sp.triu(sp.block_diag(blocks), format="csc")

    def _box_limits(self) -> dict[str, np.ndarray]:
        """(K, 3) knot bounds (Φ, Ω tightened for the segments) and (K, 2) jerk bounds."""
        lo, hi, jerk = np.zeros((self.k, 3)), np.zeros((self.k, 3)), np.zeros((self.k, 2))
        for j, lim in enumerate(self.limits):
            m_angle, m_vel = segment_margins(self.spacing, _abs_max(lim.acceleration),
                                             _abs_max(lim.jerk))
            for comp, (a, b), extra in ((0, lim.angle, m_angle), (1, lim.velocity, m_vel),
                                        (2, lim.acceleration, 0.0)):
                pad = extra + SOLVER_MARGIN * (b - a)
                lo[j, comp], hi[j, comp] = a + pad, b - pad
            a, b = lim.jerk
            jerk[j] = a + SOLVER_MARGIN * (b - a), b - SOLVER_MARGIN * (b - a)
        return {"lo": lo, "hi": hi, "jerk": jerk}

    # ------------------------------------------------------------------ solve
    def solve(self, start: np.ndarray, angle_range: np.ndarray, velocity_range: np.ndarray,
              tau: float, torque: TorqueRows | None = None) -> QPResult:
        """Solve for one swing, warm-started from the previous call's solution.

        start: (K, 3) (θ, θ̇, θ̈) at t_a; angle_range, velocity_range: (K, 2) allowed φ, ω at
        t* (lo = hi for the equality); tau: t* − t_a [s]. torque (with_torque only): the
        linearized rows; None leaves them unbounded. Raises InputError if τ > max_horizon.
        """
        k, m = self.k, self.m
        n1 = m + 1
        start = np.asarray(start, dtype=float)
        lengths = interval_lengths(tau, self.spacing, m)
        s = int(np.argmax(lengths > 0))             # the start knot
        t = np.concatenate([[0.0], np.cumsum(lengths)])
        lo = np.full((3, k, n1), -np.inf)          # rows θ, θ̇, θ̈ per joint and knot
        hi = np.full((3, k, n1), np.inf)
        lo[:, :, s + 1:] = self._box["lo"].T[:, :, None]
        hi[:, :, s + 1:] = self._box["hi"].T[:, :, None]
        for bound, (rng, comp) in ((0, (angle_range, 0)), (1, (velocity_range, 1))):
            rng = np.asarray(rng, dtype=float)
            exact = rng[:, 0] == rng[:, 1]          # an equality is not tightened
            lo[comp, :, m] = np.where(exact, rng[:, 0], np.maximum(lo[comp, :, m], rng[:, 0]))
            hi[comp, :, m] = np.where(exact, rng[:, 1], np.minimum(hi[comp, :, m], rng[:, 1]))
        lo[2, :, s] = hi[2, :, s] = start[:, 2]     # θ̈ at t_a is the start's
        # θ, θ̇ rows hold C z; their constant parts θ_a + θ̇_a t_i and θ̇_a move to the bounds
        offset = np.stack([start[:, :1] + start[:, 1:2] * t, np.broadcast_to(start[:, 1:2], (k, n1))])
        lo[:2] -= offset
        hi[:2] -= offset
        l, u = self._l, self._u
        l[: 3 * k * n1] = lo.reshape(-1)
        u[: 3 * k * n1] = hi.reshape(-1)
        l[self.rows_jerk] = (self._box["jerk"][:, :1] * lengths).reshape(-1)
        u[self.rows_jerk] = (self._box["jerk"][:, 1:] * lengths).reshape(-1)
        if self.with_torque:
            tlo = np.full((n1, 2), -np.inf)
            thi = np.full((n1, 2), np.inf)
            if torque is not None:
                # τ ≈ τ̄ + Dθ (θ − θ̄) + Dθ̇ (θ̇ − θ̇̄) + Dθ̈ (θ̈ − θ̈̄), θ = offθ + C_θ z, θ̇ = offθ̇ + C_θ̇ z
                ref = np.asarray(torque.reference)                       # (2, M+1, 3)
                const = (torque.tau
                         + np.einsum("nqj,jn->nq", torque.d_angle, offset[0] - ref[:, :, 0])
                         + np.einsum("nqj,jn->nq", torque.d_velocity, offset[1] - ref[:, :, 1])
                         - np.einsum("nqj,jn->nq", torque.d_acceleration, ref[:, :, 2]))
                t_lo = np.array([lim.torque[0] for lim in self.limits]) + torque.margin
                t_hi = np.array([lim.torque[1] for lim in self.limits]) - torque.margin
                tlo[s + 1:] = (t_lo - const)[s + 1:]
                thi[s + 1:] = (t_hi - const)[s + 1:]
            l[self.rows_torque] = tlo.reshape(-1)
            u[self.rows_torque] = thi.reshape(-1)
        update = {"l": l, "u": u}
        if not np.array_equal(lengths, self._lengths) or torque is not self._torque_key:
            self._lengths, self._torque_key = lengths, torque
            update["Ax"] = self._matrix(self._dense(lengths, torque)).data
        self.solver.update(**update)
        res = self.solver.solve()
        status = _status(res.info)
        elapsed = float(res.info.solve_time + res.info.update_time)
        if status is not QPStatus.SOLVED:
            return QPResult(status, int(res.info.iter), elapsed, np.zeros((k, 0, 3)), np.zeros(0))
        alpha = np.asarray(res.x).reshape(k, n1)
        _, c_theta, c_omega = self._blocks(lengths)
        knots = np.stack([offset[0] + alpha @ c_theta.T, offset[1] + alpha @ c_omega.T, alpha],
                         axis=-1)                                           # (K, M+1, 3)
        return QPResult(status, int(res.info.iter), elapsed, knots[:, s:], lengths[s:].copy())

    def reset(self) -> None:
        """Forget the previous solution: the next `solve` starts cold (from zero)."""
        self.solver.warm_start(x=np.zeros(self.n_var), y=np.zeros(self.n_con))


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

    def _segment(self, s: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, tuple]:
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.duration)
        seg = np.clip(np.searchsorted(self.times, s, side="right") - 1, 0, len(self.times) - 2)
        return seg, s - self.times[seg], s.shape

    def sample(self, s: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(angle, velocity, acceleration), each batch + s.shape, at times s [s] from t_a."""
        seg, d, _ = self._segment(s)
        x = self.knots[..., seg, :]                    # batch + s.shape + (3,)
        j = self.jerks[..., seg]
        th, om, al = x[..., 0], x[..., 1], x[..., 2]
        return (th + om * d + al * d**2 / 2 + j * d**3 / 6, om + al * d + j * d**2 / 2,
                al + j * d)

    def jerk(self, s: np.ndarray | float) -> np.ndarray:
        """batch + s.shape: the jerk at times s [rad/s³] (right-continuous)."""
        seg, _, _ = self._segment(s)
        return self.jerks[..., seg]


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
                     angle: np.ndarray, velocity: np.ndarray) -> np.ndarray:
    """θ̈ (..., n + 1) moved by the least-norm change (θ̈ at t_a kept) that lands on (φ, ω).

    OSQP meets the terminal equalities to about eps; the terminal (θ, θ̇) are linear in θ̈
    (the weights of `SwingQP._blocks` for the last knot), so two equations fix them exactly.
    """
    t = np.concatenate([[0.0], np.cumsum(lengths)])
    tau = t[-1]
    g = np.zeros((2, len(t)))
    g[1, :-1] += lengths / 2
    g[1, 1:] += lengths / 2
    g[0, :-1] += (tau - t[:-1]) * lengths / 2 - lengths**2 / 6
    g[0, 1:] += (tau - t[:-1]) * lengths / 2 - lengths**2 / 3
    g = g[:, 1:]
    end = integrate(start, alpha, lengths)[..., -1, :2]
    residual = np.stack([angle, velocity], axis=-1) - end          # (..., 2)
    step = np.linalg.solve(g @ g.T, residual[..., None])[..., 0]
    out = np.array(alpha, dtype=float)
    out[..., 1:] += step @ g
    return out


def spline_violations(spline_knots: np.ndarray, lengths: np.ndarray, limits: object,
                      tol: float = 1e-9) -> np.ndarray:
    """batch: exact `Violation` flags of a jerk spline against one joint's limits.

    Acceleration is linear on a segment (extremes at knots), velocity peaks where θ̈ = 0,
    the angle where θ̇ = 0 (roots of a quadratic); all inside each segment, closed form.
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
    for flag, values, (lo, hi) in ((Violation.ANGLE, cand_a, limits.angle),
                                   (Violation.VELOCITY, cand_v, limits.velocity),
                                   (Violation.ACCELERATION, [x[..., 2]], limits.acceleration),
                                   (Violation.JERK, [j], limits.jerk)):
        bad = np.zeros(reason.shape, dtype=bool)
        for v in values:
            bad |= np.any((v < lo - tol) | (v > hi + tol), axis=-1)
        reason |= np.where(bad, int(flag), 0)
    return reason


# ---------------------------------------------------------------------- the generator

_FAILURE_FLAGS = {QPStatus.INFEASIBLE: Violation.DURATION,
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
                   ) -> tuple[QPStatus, np.ndarray | None, np.ndarray]:
        """Solve, correct the terminal exactly when it is an equality; returns knots or None."""
        res = qp.solve(start[None], np.array([angle]), np.array([velocity]), tau)
        if res.status is not QPStatus.SOLVED:
            return res.status, None, res.lengths
        alpha = res.knots[0, :, 2]
        end = res.knots[0, -1]
        phi = angle[0] if angle[0] == angle[1] else end[0]
        omega = velocity[0] if velocity[0] == velocity[1] else end[1]
        alpha = correct_terminal(start, alpha, res.lengths, phi, omega)
        return res.status, integrate(start, alpha, res.lengths), res.lengths

    def plan(self, start: StartState, terminal: Terminal, tau: float,
             limits: JointLimits) -> JerkSpline:
        """The QP's trajectories, batch = broadcast of start and terminal; see `JerkSpline`."""
        phi_a, omega_a, psi_a, tau = validate_problem(start, tau, limits, terminal)
        qp = self.qp(limits)
        lengths = interval_lengths(tau, qp.spacing, qp.m)
        lengths = lengths[np.argmax(lengths > 0):]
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
        st, kn, lengths = self._solve_one(qp, x0, angle, velocity, tau)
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
