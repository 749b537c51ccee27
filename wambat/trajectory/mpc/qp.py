"""The sparse swing QP behind `wambat.trajectory.mpc`: states at every control period, OSQP.

Per joint j and knot i = 0..M (at t* − (M − i) Δ, Δ = the control period, 2 ms) the state
x_i = (θ_i, θ̇_i, θ̈_i) and per interval i < M the jerk u_i are variables. Rows (l ≤ Az ≤ u):

* dynamics, exact for a constant jerk over Δ: x_{i+1} − A x_i − B u_i = 0 (3-5 nnz a row),
      A = [[1, Δ, Δ²/2], [0, 1, Δ], [0, 0, 1]],  B = (Δ³/6, Δ²/2, Δ);
* one identity row per state and per jerk: their bounds carry everything that changes from
  cycle to cycle: knots up to the first knot s after t_a pinned (l = u) to the lead-in
  cubic, the later ones inside Φ, Ω (tightened by the between-knot overshoot), Ψ, the jerk
  range, the terminal (φ, ω) at knot M as an equality;
* optionally two torque rows per knot: τ linearized about a reference plan (Pinocchio's RNEA
  derivatives), 6 nnz a row (both joints' states at that knot).

The variables are scaled (θ by the angle range's width, θ̇ by it over T, θ̈ over T², the
jerk over T³, T a time unit), so the dynamics rows keep O(1) coefficients; the rows are in
units of each component's range (so eps is a fraction of it). A warm cycle starts OSQP at
the QP's exact optimum when the structured active-set solve of `_mpc_active` applies (then
OSQP stops after one iteration, and the pinned rows are opened one-sided so that OSQP keeps
its factorization), else from the primal-dual step of `_mpc_warm.terminal_step`. The cost
½ zᵀPz = Σ w_j (u / J_max)² Δ + w_a (θ̈ / Ψ_max)² Δ is diagonal. The sparsity and the
values of A and P never change with τ or t_a: a cycle updates only l and u (and A's values
when the torque rows are re-linearized).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from types import SimpleNamespace
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp

from wambat.errors import InputError
from wambat.trajectory.mpc import active_set as _mpc_active
from wambat.trajectory.mpc import kernels as _mpc_jit
from wambat.trajectory.mpc.osqp_problem import OsqpProblem, status
from wambat.trajectory.mpc.qp_types import (
    MIN_INTERVALS,
    QPResult,
    QPStatus,
    SwingQPSettings,
    TorqueRows,
    knot_grid,
    lead_in,
    segment_margins,
)
from wambat.trajectory.mpc.warm_start import ACTIVE_DUAL, moved_start

if TYPE_CHECKING:
    from wambat.config import JointLimits

__all__ = [  # the settings, inputs and results re-exported from `_mpc_types`
    "ACTIVE_DUAL",
    "MIN_INTERVALS",
    "QPResult",
    "QPStatus",
    "SwingQP",
    "SwingQPSettings",
    "TorqueRows",
    "knot_grid",
    "lead_in",
    "segment_margins",
]

# OSQP meets its constraints to about eps (1e-3 of each range; no polishing, to keep
# re-solves cheap): the QP's bounds are pulled in by this fraction of each range so that the
# swing rebuilt exactly from OSQP's jerks still lies inside the true ones (2e-3 left 7 of
# 30 noisy re-plans outside a range).
SOLVER_MARGIN = 4e-3
# OSQP tests for convergence every this many iterations (default 25): a warm re-solve often
# needs fewer, and a test costs about one iteration.
CHECK_EVERY = 5
# A torque row without a limit (no rows yet, or a pinned knot) gets ±this [N m] rather than
# ±∞: OSQP refactorizes its KKT matrix whenever a row changes type (equality, inequality,
# free), and the pinned knots move every cycle.
TORQUE_OPEN = 1e6
# When a warm cycle starts OSQP at the QP's optimum (`_mpc_active`), the pinned box rows
# (knots up to s, jerks before s; l = u) are opened by this (in units of each range) on
# the side their dual does not press on (`_mpc_jit.open_pins`): the optimum stays optimal,
# and the rows stay inequalities from cycle to cycle. OSQP classes a row as an equality
# when u − l < 1e-4 after its own scaling (which shrinks the θ̈ and jerk rows by up to
# ≈ 100 here) and refactorizes its KKT matrix whenever a row changes class, as the pinned
# knots did every cycle (≈ 0.3 ms at 200 knots, 0.6 ms with torque rows).
PIN_BAND = 1.0
# The problem without torque rows (`SwingQP._free`) is only started at the exact optimum,
# which it confirms in one iteration; if it has not after this many, the problem with the
# torque rows is solved from the same start instead.
FREE_MAX_ITER = 25
# `SwingQP.refine` divides eps by this.
REFINE_FACTOR = 10.0
# The box rows are scaled by 1 over each component's range, so OSQP's tolerance eps means a
# fraction of the range; the dynamics rows by this over it: their residuals add up along the
# swing when it is rebuilt exactly from the jerks. (1: more limit violations after the
# rebuild at eps = 1e-3; 30: 4x the cold iterations.)
DYNAMICS_WEIGHT = 3.0


def _abs_max(pair: Sequence[float]) -> float:
    return max(abs(float(v)) for v in pair)


class SwingQP:
    """One OSQP problem of fixed sparsity for K joints (K = 2 with torque rows).

    Variables (scaled, see the module docstring): the states x_i (K, M+1, 3), then the jerks
    u_i (K, M). limits: K `JointLimits` (finite jerk ranges). with_torque: two torque rows per
    knot, set by `solve(..., torque=TorqueRows)`. Reuse one instance across cycles: every
    `solve` warm-starts from the previous solution (or from `guess`).
    """

    def __init__(self, limits: Sequence[JointLimits], settings: SwingQPSettings | None = None,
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
        self.times = np.arange(self.m + 1) * self.spacing
        k, n1 = self.k, self.m + 1
        self.n_state = k * n1 * 3
        self.n_var = self.n_state + k * self.m
        t_unit = self.settings.time_unit
        width = np.array([float(lim.angle[1] - lim.angle[0]) for lim in self.limits])
        # physical = scale * variable: (K, 4) for θ, θ̇, θ̈, jerk
        self.scale = width[:, None] / t_unit ** np.arange(4)[None, :]
        self._var_scale = np.concatenate([
            np.broadcast_to(self.scale[:, None, :3], (k, n1, 3)).reshape(-1),
            np.broadcast_to(self.scale[:, 3:], (k, self.m)).reshape(-1)])
        self._comp_lim = np.array([[float(lim.angle[1] - lim.angle[0]), _abs_max(lim.velocity),
                                    _abs_max(lim.acceleration), _abs_max(lim.jerk)]
                                   for lim in self.limits])               # (K, 4)
        self._lim_scale = np.concatenate([
            np.broadcast_to(self._comp_lim[:, None, :3], (k, n1, 3)).reshape(-1),
            np.broadcast_to(self._comp_lim[:, 3:], (k, self.m)).reshape(-1)])
        self.rows_dyn = slice(0, k * self.m * 3)
        self.rows_box = slice(self.rows_dyn.stop, self.rows_dyn.stop + self.n_var)
        self.rows_torque = slice(self.rows_box.stop,
                                 self.rows_box.stop + (2 * n1 if with_torque else 0))
        self.n_con = self.rows_torque.stop
        self._box = self._box_limits()
        # prepared once (a cycle only overwrites the pinned and terminal entries): the box
        # rows' scaled bounds without pinning, and the row indices per joint
        self._inv_lim = 1.0 / self._lim_scale
        self._box_l0, self._box_u0 = (np.concatenate([
            np.broadcast_to(self._box[side][:, None, :3], (k, n1, 3)).reshape(-1),
            np.broadcast_to(self._box[side][:, 3:], (k, self.m)).reshape(-1)]) * self._inv_lim
            for side in ("lo", "hi"))
        self._x_idx = np.arange(self.n_state).reshape(k, n1 * 3)        # states of each joint
        self._u_idx = self.n_state + np.arange(k * self.m).reshape(k, self.m)   # jerks
        self._dyn_idx = np.arange(k * self.m * 3).reshape(k, self.m * 3)
        self._torque_key: object = None
        self._torque_const: tuple | None = None
        self._torque_lo = np.array([float(lim.torque[0]) for lim in self.limits])   # [N m]
        self._torque_hi = np.array([float(lim.torque[1]) for lim in self.limits])
        self._l = np.zeros(self.n_con)
        self._u = np.zeros(self.n_con)
        self._build()

    # ------------------------------------------------------------------ indices
    def state_index(self, joint: int | np.ndarray, knot: int | np.ndarray,
                    comp: int | np.ndarray) -> np.ndarray:
        """Variable index of component comp (0 θ, 1 θ̇, 2 θ̈) of joint's state at knot."""
        return (np.asarray(joint) * (self.m + 1) + np.asarray(knot)) * 3 + np.asarray(comp)

    def jerk_index(self, joint: int | np.ndarray, interval: int | np.ndarray) -> np.ndarray:
        """Variable index of joint's jerk on interval (knot interval → interval + 1)."""
        return self.n_state + np.asarray(joint) * self.m + np.asarray(interval)

    # ------------------------------------------------------------------ structure
    def _dynamics(self) -> sp.coo_matrix:
        """x_{i+1} − A x_i − B u_i = 0 in physical units, (3 K M, n_var)."""
        h, k, m = self.spacing, self.k, self.m
        a = np.array([[1.0, h, h**2 / 2], [0.0, 1.0, h], [0.0, 0.0, 1.0]])
        b = np.array([h**3 / 6, h**2 / 2, h])
        rows, cols, vals = [], [], []
        j: np.ndarray       # index grids, then flattened
        i: np.ndarray
        c: np.ndarray
        j, i, c = np.meshgrid(np.arange(k), np.arange(m), np.arange(3), indexing="ij")
        row = ((j * m + i) * 3 + c).reshape(-1)
        j, i, c = j.reshape(-1), i.reshape(-1), c.reshape(-1)
        rows.append(row)
        cols.append(self.state_index(j, i + 1, c))
        vals.append(np.ones(row.size))
        for cc in range(3):
            coef = a[c, cc]
            keep = coef != 0
            rows.append(row[keep])
            cols.append(self.state_index(j, i, cc)[keep])
            vals.append(-coef[keep])
        rows.append(row)
        cols.append(self.jerk_index(j, i))
        vals.append(-b[c])
        return sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                             shape=(3 * k * m, self.n_var))

    def _torque_block(self, torque: TorqueRows | None) -> sp.coo_matrix:
        """Rows 2i + q: Σ_j,c ∂τ_q/∂x_{j,c} at knot i (physical units), (2(M+1), n_var)."""
        n1 = self.m + 1
        i, q, j, c = np.meshgrid(np.arange(n1), np.arange(2), np.arange(2), np.arange(3),
                                 indexing="ij")
        rows = (2 * i + q).reshape(-1)
        cols = self.state_index(j, i, c).reshape(-1)
        if torque is None:
            vals = np.ones(rows.size)   # the pattern only
        else:
            d = np.stack([torque.d_angle, torque.d_velocity, torque.d_acceleration], axis=-1)
            vals = d.reshape(-1)         # (M+1, 2 q, 2 j, 3 c) in meshgrid order
        return sp.coo_matrix((vals, (rows, cols)), shape=(2 * n1, self.n_var))

    def _matrix(self, torque: TorqueRows | None) -> sp.csc_matrix:
        """The scaled constraint matrix (pattern fixed: explicit zeros are kept)."""
        blocks = [self._dynamics(), sp.coo_matrix(sp.eye(self.n_var)), ]
        if self.with_torque:
            blocks.append(self._torque_block(torque))
        row_parts, col_parts, val_parts, r0 = [], [], [], 0
        for b in blocks:
            row_parts.append(b.row + r0)
            col_parts.append(b.col)
            val_parts.append(b.data)
            r0 += b.shape[0]
        n_fixed = val_parts[0].size + val_parts[1].size   # entries before the torque rows
        rows, cols = np.concatenate(row_parts), np.concatenate(col_parts)
        vals = np.concatenate(val_parts)
        # scaled variables: A_phys diag(scale); rows in units of the limits (OSQP's
        # tolerances then mean fractions of the ranges), the dynamics DYNAMICS_WEIGHT tighter
        row_scale = np.ones(self.n_con)
        row_scale[self.rows_box] = 1.0 / self._lim_scale
        row_scale[self.rows_dyn] = DYNAMICS_WEIGHT / np.broadcast_to(
            self._comp_lim[:, None, :3], (self.k, self.m, 3)).reshape(-1)
        self._row_scale = row_scale
        entry_scale = self._var_scale[cols] * row_scale[rows]
        vals = vals * entry_scale
        order = np.lexsort((rows, cols))
        if self.with_torque:   # where the torque rows' entries sit in the CSC data, scaled
            place = np.empty(order.size, dtype=np.int64)
            place[order] = np.arange(order.size)
            self._torque_pos = place[n_fixed:]
            self._torque_scale = entry_scale[n_fixed:]
        rows, cols, vals = rows[order], cols[order], vals[order]
        indptr = np.concatenate([[0], np.cumsum(np.bincount(cols, minlength=self.n_var))])
        return sp.csc_matrix((vals, rows, indptr), shape=(self.n_con, self.n_var))

    def _torque_data(self, torque: TorqueRows) -> np.ndarray:
        """The CSC values of `_matrix(torque)` (made current): only the torque rows' entries
        change, written where they sit (the pattern is fixed)."""
        d = np.stack([torque.d_angle, torque.d_velocity, torque.d_acceleration], axis=-1)
        self._a_data[self._torque_pos] = d.reshape(-1) * self._torque_scale
        return self._a_data

    def _cost(self) -> sp.csc_matrix:
        """Diagonal P: ½ zᵀPz = Σ w_j (u/J)² Δ + w_a (θ̈/Ψ)² Δ in the scaled variables."""
        s, dt, n1 = self.settings, self.spacing, self.m + 1
        diag = np.zeros(self.n_var)
        for j, lim in enumerate(self.limits):
            diag[self.state_index(j, np.arange(n1), 2)] = (
                2.0 * s.acceleration_weight * dt / _abs_max(lim.acceleration) ** 2)
            diag[self.jerk_index(j, np.arange(self.m))] = (
                2.0 * s.jerk_weight * dt / _abs_max(lim.jerk) ** 2)
        self._p_u = np.array([2.0 * s.jerk_weight * dt / _abs_max(lim.jerk) ** 2
                              for lim in self.limits])
        self._p_a = np.array([2.0 * s.acceleration_weight * dt / _abs_max(lim.acceleration) ** 2
                              for lim in self.limits])
        diag *= self._var_scale**2
        return sp.diags(diag).tocsc()

    def _build(self) -> None:
        s = self.settings
        a = self._matrix(None)
        self._nnz = a.nnz
        # the current matrix's values (torque rows: their last update); its CSC arrays are
        # those of Aᵀ in CSR (`_mpc_jit.warm_vectors`)
        self._a_data = a.data.copy()
        self._a_t = sp.csr_matrix((self._a_data, a.indices, a.indptr),
                                  shape=(self.n_var, self.n_con))
        cost = self._cost()
        self._p_diag = cost.diagonal()
        # a box row's coefficient on its variable (scaled): variable and row scaling
        self._box_coef = self._var_scale * self._inv_lim
        # OSQP is set up with every row in the class it has in a warm cycle (dynamics and
        # the terminal (φ, ω) equalities, the other box rows inequalities: the templates),
        # since it refactorizes when a row changes class; set up with the box rows free,
        # each bucket's first cycle refactorized (≈ 0.4 ms more at a change of bucket)
        self._l[:] = 0.0
        self._u[:] = 0.0
        self._l[self.rows_box] = self._box_l0
        self._u[self.rows_box] = self._box_u0
        terminal = self.rows_box.start + self._x_idx[:, self.m * 3: self.m * 3 + 2].reshape(-1)
        self._u[terminal] = self._l[terminal]
        self._l[self.rows_torque] = -TORQUE_OPEN
        self._u[self.rows_torque] = TORQUE_OPEN
        options = dict(verbose=False, warm_starting=True, polishing=False, rho=s.rho,
                       eps_abs=s.eps, eps_rel=s.eps, max_iter=s.max_iter,
                       **({"time_limit": s.time_limit} if s.time_limit > 0 else {}))
        self._osqp = OsqpProblem(cost, a, self._l, self._u, check_termination=CHECK_EVERY,
                                 **options)
        # the `osqp.OSQP` object of the problem with all rows (with torque rows, a cycle may
        # have solved `_free` instead: `last_free`)
        self.solver = self._osqp.solver
        # with torque rows: the same QP without them (`solve`: used when the exact start's
        # optimum meets them); only ever started at an optimum, so a test every iteration
        nf = self.rows_torque.start
        self._free = (OsqpProblem(cost, a[:nf], self._l[:nf], self._u[:nf],
                                  check_termination=1, **(options | {"max_iter": FREE_MAX_ITER}))
                      if self.with_torque else None)
        self._last_osqp = self._osqp        # the problem the last `solve` ran (`refine`)
        self.last_free = False              # whether it was the one without torque rows
        self._matrix_stale = False          # the torque rows' values not yet given to OSQP
        self.pin_band = PIN_BAND
        self._posed: tuple[np.ndarray, np.ndarray] | None = None   # box l, u before opening
        self.last_exact: int | None = None   # `_mpc_active` code of the last warm start
        self._y_solved = np.zeros(self.n_con)
        self._last_iterate = (np.zeros(self.n_var), np.zeros(self.n_con))
        self._solved_rho = self.settings.rho
        # set by a change of bucket (`_mpc_buckets.take_over`): ρ and the iterate OSQP is to
        # continue from, given to it only when it iterates from them
        self._rho_pending: float | None = None
        self._iterate_pending = False
        self._rho_moved = False      # OSQP iterated more than once since ρ was last read

    @property
    def _direct(self) -> bool:
        """Whether OSQP's extension object is called directly (`OsqpProblem.direct`)."""
        return self._osqp.direct

    @_direct.setter
    def _direct(self, value: bool) -> None:
        for problem in self._problems():
            problem.direct = value

    def _problems(self) -> tuple[OsqpProblem, ...]:
        return (self._osqp,) if self._free is None else (self._osqp, self._free)

    def _box_limits(self) -> dict[str, np.ndarray]:
        """(K, 4) lower and upper bounds of θ, θ̇, θ̈ (Φ, Ω tightened), jerk [physical]."""
        lo, hi = np.zeros((self.k, 4)), np.zeros((self.k, 4))
        for j, lim in enumerate(self.limits):
            m_angle, m_vel = segment_margins(self.spacing, _abs_max(lim.acceleration),
                                             _abs_max(lim.jerk))
            for comp, (a, b), extra in ((0, lim.angle, m_angle), (1, lim.velocity, m_vel),
                                        (2, lim.acceleration, 0.0), (3, lim.jerk, 0.0)):
                pad = extra + SOLVER_MARGIN * (b - a)
                lo[j, comp], hi[j, comp] = a + pad, b - pad
        return {"lo": lo, "hi": hi}

    # ------------------------------------------------------------------ solve
    def solve(self, start: np.ndarray, angle_range: np.ndarray, velocity_range: np.ndarray,
              tau: float, start_jerk: np.ndarray | None = None,
              torque: TorqueRows | None = None,
              guess: np.ndarray | Callable[[], np.ndarray] | None = None) -> QPResult:
        """Solve for one swing, warm-started from the previous call's solution.

        start: (K, 3) (θ, θ̇, θ̈) at t_a; angle_range, velocity_range: (K, 2) allowed φ, ω at
        t* (lo = hi for the equality); tau: t* − t_a [s]; start_jerk: (K,) jerk of the
        lead-in to the first knot [rad/s³] (default 0); torque (with_torque only): the
        linearized rows (None leaves them unbounded); guess: (K, M+1, 3) states at the knots
        (or a call returning them, made only when read) for a warm start: when the exact
        optimum of `_mpc_active` does not apply, only its θ̈ after the first knot s is read (the
        knots up to s are pinned, θ and θ̇ integrated exactly from there, the swing moved onto
        the terminal state with the duals: `_mpc_warm.moved_start`).
        Raises InputError if the swing has more than M full intervals of Δ (τ ≥ (M + 1) Δ;
        τ up to a lead-in of less than Δ beyond max_horizon is still solved).
        """
        k, m = self.k, self.m
        n1 = m + 1
        self.last_exact = None       # set when a warm start is tried (`_exact_start`)
        self.last_free = False
        n, h0 = self.grid(tau)
        if n < MIN_INTERVALS:
            return QPResult(QPStatus.HORIZON_TOO_SHORT, 0, 0.0, np.zeros((k, 0, 3)), h0)
        s = m - n                                   # the first knot after t_a
        start = np.asarray(start, dtype=float)
        jerk0 = np.zeros(k) if start_jerk is None else np.asarray(start_jerk, dtype=float)
        angle_range = np.asarray(angle_range, dtype=float)
        velocity_range = np.asarray(velocity_range, dtype=float)
        box = self._box
        l, u = self._l, self._u
        l_box, u_box = l[self.rows_box], u[self.rows_box]              # views
        if _mpc_jit.available():      # the same bounds in one compiled pass
            pinned = _mpc_jit.box_bounds(
                l_box, u_box, self._box_l0, self._box_u0, self._inv_lim, box["lo"],
                box["hi"], angle_range, velocity_range, start, jerk0, s, h0, self.spacing)
        else:
            pinned = self._box_bounds(l_box, u_box, angle_range, velocity_range, start, jerk0,
                                      s, h0)
        if self.with_torque:
            tlo = l[self.rows_torque].reshape(n1, 2)         # views: (knot, torque)
            thi = u[self.rows_torque].reshape(n1, 2)
            if torque is None:
                tlo[:], thi[:] = -TORQUE_OPEN, TORQUE_OPEN
            else:
                # τ ≈ τ̄ + D (x − x̄) ∈ [τ_lo, τ_hi]  ⇔  D x ∈ [τ_lo − τ̄ + D x̄, τ_hi − τ̄ + D x̄]
                # (the constant is kept while the rows' arrays are: warm cycles keep them)
                key = (torque.d_angle, torque.d_velocity, torque.d_acceleration, torque.tau,
                       torque.reference)
                cached = self._torque_const
                if cached is None or any(x is not y for x, y in zip(cached[0], key, strict=True)):
                    d = np.stack([torque.d_angle, torque.d_velocity, torque.d_acceleration],
                                 axis=2)
                    cached = (key, torque.tau - np.einsum("nqcj,jnc->nq", d, torque.reference))
                    self._torque_const = cached
                const = cached[1]
                tlo[: s + 1], thi[: s + 1] = -TORQUE_OPEN, TORQUE_OPEN   # up to s: pinned
                np.subtract(self._torque_lo + torque.margin, const[s + 1:], out=tlo[s + 1:])
                np.subtract(self._torque_hi - torque.margin, const[s + 1:], out=thi[s + 1:])
            if torque is not None and torque.d_angle is not self._torque_key:
                # the matrix values of these rows: in A's data (and Aᵀ) now, given to OSQP
                # (a refactorization) only when the problem with torque rows is solved
                self._torque_key = torque.d_angle
                self._torque_data(torque)
                self._matrix_stale = True
        z = y = None
        self._posed = None
        if guess is not None:
            target = np.empty((k, 2))                   # the terminal (φ, ω) (range lo)
            target[:, 0] = angle_range[:, 0]
            target[:, 1] = velocity_range[:, 0]
            z, y = self._exact_start(s, pinned, jerk0, target, angle_range, velocity_range,
                                     torque)
            if z is None:     # not the QP's optimum: the step of `_mpc_warm` instead
                states = guess() if callable(guess) else guess
                z, y = moved_start(self, np.asarray(states, dtype=float), s, pinned, jerk0,
                                   target)
                self._osqp.set_check_every(CHECK_EVERY)
            else:   # OSQP starts at the optimum: a test after every iteration, and the
                # pinned rows one-sided (PIN_BAND): their class no longer changes with s
                self._posed = (l_box.copy(), u_box.copy())   # for `rows`: pins as posed
                assert y is not None       # `_exact_start` gives both or neither
                y_box = y[self.rows_box]
                if _mpc_jit.available():
                    _mpc_jit.open_pins(l_box, u_box, y_box, s, k, m, self.pin_band)
                else:
                    self._open_pins(l_box, u_box, y_box, s)
        # At the exact optimum the torque rows hold (`_exact_start` checked them) with zero
        # duals: it is also the optimum of the QP without them, which OSQP confirms in one
        # iteration of a smaller KKT system (≈ half the time), without their refactorization.
        self._last_solve = (s, h0, pinned)
        spent = (0, 0.0)       # a failed solve of `_free` (not seen): its iterations, time
        if self._free is not None and self._posed is not None:
            res = self._run(self._free, z, y)
            if res is not None and status(res.info) is QPStatus.SOLVED:
                return self._result(res, s, h0, pinned)
            if res is not None:
                spent = (int(res.info.iter), float(res.info.solve_time + res.info.update_time))
        exact = self._posed is not None
        self._osqp.set_check_every(1 if exact else CHECK_EVERY)
        if self._matrix_stale:
            self._osqp.update_matrix(self._a_data)
            self._matrix_stale = False
        # OSQP iterates (no exact start, or `_free` did not confirm it): the ρ taken over
        if (not exact or spent[0] > 0) and self._rho_pending is not None:
            if self._rho_pending != self._osqp.rho():
                self._osqp.set_rho(self._rho_pending)
            self._rho_pending = None
        if z is None and (self._iterate_pending or self._last_osqp is not self._osqp):
            z, y = self._last_iterate    # taken over, or the other problem's solution
        self._iterate_pending = False
        res = self._run(self._osqp, z, y)
        if res is None:     # a row with l > u: no solution
            return QPResult(QPStatus.INFEASIBLE, *spent, np.zeros((k, 0, 3)), h0)
        return self._result(res, s, h0, pinned, spent)

    def _run(self, problem: OsqpProblem, z: np.ndarray | None, y: np.ndarray | None
             ) -> SimpleNamespace | None:
        """OSQP's result for `problem` (this QP's, or `_free`: its rows without the torque
        rows) with the current bounds, from (z, y) if given; None if a row has l > u."""
        nc = self.n_con if problem is self._osqp else self.rows_torque.start
        if not problem.update_bounds(self._l[:nc], self._u[:nc]):
            return None
        if z is not None:
            assert y is not None           # a start is a primal-dual pair
            problem.warm_start(z, y[:nc])
        self._last_osqp, self.last_free = problem, problem is not self._osqp
        return problem.solve()

    def _open_pins(self, l_box: np.ndarray, u_box: np.ndarray, y_box: np.ndarray,
                   s: int) -> None:
        """The NumPy reference of `_mpc_jit.open_pins`: each pinned box row widened by
        2 PIN_BAND on the side its dual does not press on."""
        pins = np.concatenate([self._x_idx[:, : (s + 1) * 3].reshape(-1),
                               self._u_idx[:, :s].reshape(-1)])
        up = y_box[pins] > 0
        l_box[pins[up]] -= 2 * self.pin_band
        u_box[pins[~up]] += 2 * self.pin_band

    def _exact_start(self, s: int, pinned: np.ndarray, jerk0: np.ndarray, target: np.ndarray,
                     angle_range: np.ndarray, velocity_range: np.ndarray,
                     torque: TorqueRows | None) -> tuple[np.ndarray | None, np.ndarray | None]:
        """(z, y): the QP's optimum by the structured active-set solve of `_mpc_active`
        (working set from the last solution's duals), or (None, None) when it is not the
        optimum: the terminal rows are ranges, the solve fails, or the solution leaves a θ,
        θ̇ box or a torque row (neither is in the solve)."""
        if not (angle_range[:, 0].tolist() == angle_range[:, 1].tolist()
                and velocity_range[:, 0].tolist() == velocity_range[:, 1].tolist()):
            self.last_exact = _mpc_active.NOT_EQUALITY
            return None, None
        a_t = self._a_t
        code, z, y = _mpc_active.exact_start(
            s, pinned, jerk0, target, self._box["lo"], self._box["hi"], self._p_u, self._p_a,
            self.spacing, self._y_solved, self._row_scale, self._var_scale, self._p_diag,
            a_t.indptr, a_t.indices, a_t.data, self._box_coef, self.rows_box.start,
            ACTIVE_DUAL)
        if code == _mpc_active.EXACT and self.with_torque and torque is not None:
            n1 = self.m + 1
            if not _mpc_active.torque_rows_hold(
                    z, self._var_scale, s, self.m, torque.d_angle, torque.d_velocity,
                    torque.d_acceleration, self._l[self.rows_torque].reshape(n1, 2),
                    self._u[self.rows_torque].reshape(n1, 2)):
                code = _mpc_active.TORQUE_ROWS
        self.last_exact = code
        return (z, y) if code == _mpc_active.EXACT else (None, None)

    def _box_bounds(self, l_box: np.ndarray, u_box: np.ndarray, angle_range: np.ndarray,
                    velocity_range: np.ndarray, start: np.ndarray, jerk0: np.ndarray, s: int,
                    h0: float) -> np.ndarray:
        """Write the box rows' scaled bounds for one cycle into l_box, u_box (the NumPy
        reference of `_mpc_jit.box_bounds`); returns the pinned states (K, s+1, 3).

        From the templates (Φ, Ω tightened, Ψ, the jerk range), the terminal (φ, ω) range
        at knot M (an equality is not tightened), the knots up to s pinned to the lead-in
        cubic (extended backwards before t_a) and the jerks before s to the lead-in jerk:
        consistent with the dynamics rows."""
        k, m, box, inv = self.k, self.m, self._box, self._inv_lim
        n1 = m + 1
        l_box[:], u_box[:] = self._box_l0, self._box_u0
        for comp, rng in ((0, angle_range), (1, velocity_range)):
            rng = np.asarray(rng, dtype=float)
            exact = rng[:, 0] == rng[:, 1]
            idx = self._x_idx[:, m * 3 + comp]
            l_box[idx] = np.where(exact, rng[:, 0], np.maximum(box["lo"][:, comp], rng[:, 0])
                                  ) * inv[idx]
            u_box[idx] = np.where(exact, rng[:, 1], np.minimum(box["hi"][:, comp], rng[:, 1])
                                  ) * inv[idx]
        rel = (np.arange(s + 1) - s) * self.spacing + h0            # knot times after t_a
        pinned = lead_in(start[:, None, :], jerk0[:, None], rel)
        flat = pinned.reshape(k, -1)
        for j in range(k):                     # contiguous row ranges: slices, not indices
            x0, u0 = j * n1 * 3, self.n_state + j * m
            rows = slice(x0, x0 + (s + 1) * 3)
            l_box[rows] = u_box[rows] = flat[j] * inv[rows]
            rows = slice(u0, u0 + s)
            l_box[rows] = u_box[rows] = jerk0[j] * inv[rows]
        return pinned

    def _result(self, res: SimpleNamespace, s: int, h0: float, pinned: np.ndarray,
                spent: tuple[int, float] = (0, 0.0)) -> QPResult:
        """The `QPResult` of OSQP's result `res` (of the problem `_last_osqp`), with the
        iterations and time `spent` before it on a failed solve of `_free` added."""
        k, m = self.k, self.m
        n1 = m + 1
        self.last_info = res.info
        state = status(res.info)
        iterations = int(res.info.iter) + spent[0]
        elapsed = float(res.info.solve_time + res.info.update_time) + spent[1]
        if res.info.iter > 1 and self._last_osqp is self._osqp:
            # OSQP may have adapted ρ (every adaptive_rho_interval ≥ 2 iterations; also in a
            # failed solve): read on the next solved one; it is OSQP's own from now on
            self._rho_moved = True
            self._rho_pending = None
        if state is not QPStatus.SOLVED:
            return QPResult(state, iterations, elapsed, np.zeros((k, 0, 3)), h0)
        y = np.zeros(self.n_con)      # without torque rows: their duals 0
        y[: len(res.y)] = res.y
        self._y_solved = y
        # a bucket change moves only a solved iterate, with the step size OSQP had adapted
        # for it (x copied so that nothing here aliases OSQP's result; y is not changed in
        # place)
        self._last_iterate = (np.array(res.x, dtype=np.float64), y)
        if self._rho_moved:
            self._solved_rho = self.rho()
            self._rho_moved = False
        if _mpc_jit.available():       # the same values in one compiled pass
            knots, jerks = _mpc_jit.unpack_solution(res.x, self._var_scale, pinned, s, k, m)
            return QPResult(state, iterations, elapsed, knots, h0, jerks)
        z = np.asarray(res.x) * self._var_scale
        x = z[: self.n_state].reshape(k, n1, 3)
        jerks = z[self.n_state:].reshape(k, m)
        x[:, s] = pinned[:, s]          # exact (OSQP meets the pinning only to eps)
        return QPResult(state, iterations, elapsed, x[:, s:].copy(), h0, jerks[:, s:].copy())

    def pack(self, states: np.ndarray, s: int, pinned: np.ndarray,
             jerk0: np.ndarray) -> np.ndarray:
        """Scaled variable vector from states (K, M+1, 3): knots ≤ s replaced by `pinned`,
        jerks from the θ̈ differences (before s: the lead-in jerk)."""
        states = states.copy()
        states[:, : s + 1] = pinned
        jerk = np.diff(states[:, :, 2], axis=1) / self.spacing
        jerk[:, :s] = jerk0[:, None]
        return np.concatenate([states.reshape(-1), jerk.reshape(-1)]) / self._var_scale

    def unpack(self, z: np.ndarray) -> np.ndarray:
        """(K, M+1, 3) physical states at the knots from a scaled variable vector."""
        return (z * self._var_scale)[: self.n_state].reshape(self.k, self.m + 1, 3)

    def rho(self) -> float:
        """OSQP's step size ρ for its next iterations: the initial one, as adapted by the
        solves since (or taken over from another bucket, `_mpc_buckets.take_over`)."""
        if self._rho_pending is not None:
            return self._rho_pending
        return self._osqp.rho()

    def set_rho(self, rho: float) -> None:
        """Set OSQP's step size ρ (one refactorization; replaces one taken over)."""
        self._osqp.set_rho(rho)
        self._rho_pending = None

    def set_time_limit(self, seconds: float) -> None:
        """OSQP's time budget per solve from now on [s] (0: none), e.g. warm cycles only."""
        for problem in self._problems():
            problem.set_time_limit(seconds)

    def refine(self, factor: float = REFINE_FACTOR) -> QPResult:
        """Continue the last `solve` (same bounds, from OSQP's current iterate) with eps
        divided by `factor`: for when the exact check of an eps-accurate solution fails."""
        s = self.settings
        problem = self._last_osqp
        if problem is self._osqp and self._rho_pending is not None:   # OSQP iterates now
            self.set_rho(self._rho_pending)
        problem.set_eps(s.eps / factor)
        try:
            res = problem.solve()
        finally:
            problem.set_eps(s.eps)
        return self._result(res, *self._last_solve)

    def solver_cost(self) -> sp.csc_matrix:
        """P of the QP (diagonal, scaled variables)."""
        return self._cost()

    @property
    def variable_scale(self) -> np.ndarray:
        """(n_var,) physical value of one unit of each (scaled) variable."""
        return self._var_scale.copy()

    def rows(self, torque: TorqueRows | None = None
             ) -> tuple[sp.csc_matrix, np.ndarray, np.ndarray]:
        """(A, l, u) of the last `solve` in the scaled variables (for an independent LP),
        the pinned rows as posed (l = u; OSQP had them opened one-sided, `PIN_BAND`)."""
        lo, hi = self._l.copy(), self._u.copy()
        if self._posed is not None:
            lo[self.rows_box], hi[self.rows_box] = self._posed
        return self._matrix(torque), lo, hi

    def grid(self, tau: float) -> tuple[int, float]:
        """`knot_grid(tau, Δ)`; raises InputError if the swing has more than M intervals."""
        n, h0 = knot_grid(tau, self.spacing)
        if n > self.m:
            raise InputError(f"tau = {tau!r} s exceeds the MPC's max_horizon = "
                             f"{self.m * self.spacing!r} s")
        return n, h0

    def knot_offsets(self, tau: float) -> np.ndarray:
        """(M+1,) time of each knot after t_a [s] (knots before t_a: negative)."""
        n, h0 = knot_grid(tau, self.spacing)
        return (np.arange(self.m + 1) - (self.m - n)) * self.spacing + h0

    def reset(self) -> None:
        """Forget the previous solution: the next `solve` starts cold (from zero, with the
        initial rho, not the one OSQP adapted to on the previous problem)."""
        for problem in self._problems():
            rows = self.n_con if problem is self._osqp else self.rows_torque.start
            problem.solver.update_settings(rho=self.settings.rho)
            problem.solver.warm_start(x=np.zeros(self.n_var), y=np.zeros(rows))
        self._last_osqp = self._osqp
        self._y_solved = np.zeros(self.n_con)
        self._last_iterate = (np.zeros(self.n_var), np.zeros(self.n_con))
        self._solved_rho = self.settings.rho
        self._rho_pending, self._iterate_pending, self._rho_moved = None, False, False
