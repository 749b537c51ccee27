"""Feasible arm states at one batting time t* (Sections 5 and 6): the sixteen constraints.

`StateSpace` holds what one t* fixes — the object's predicted state, the feasible poses, the
joints' states at the switch time t_a and the swing time τ = t* − t_a — and answers, batched
over any number of (pose, ω2) cells, the question of Section 6 step 2: is there an ω1 that makes
ξ = (φ1, φ2, ω1, ω2) feasible, and which?

The constraints of Fig. 10 and where they are exerted:
- (44), (48), (49) ×2: in the poses (`wambat.planning.poses`);
- (58) ×2, (61)-(64) ×2 each: the generator's reachable sets of ω_k for the given φ_k (the
  quartic's are exact, Appendix E) — step 1 for joint 2, step 2(a) for joint 1;
- (55): the impact condition, n̂ᵀ(u_o⁻ − u_b⁻) < 0 with u_bn⁻ linear in ω1 by (54), a
  half-line of ω1 (step 2(a));
- (53): the task constraint, by sampling ω1 on l subintervals of [ζ_a, ζ_b] (step 2(b)i-ii:
  the impact by `solve_batch` with W and J per pose, the crossing with `task_test`) and bisecting
  a sign change of q_y − d_y (step 2(b)iii; Illinois false position, to `task_tolerance`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache, cached_property

import numpy as np

from wambat.config import GRAVITY, JointLimits, ObjectConfig
from wambat.model.arm import Arm
from wambat.model.impact import (
    BattedObject,
    inverse_inertia_arm,
    inverse_inertia_object,
    object_after,
    solve_batch,
)
from wambat.planning import cells as cells_numpy
from wambat.planning import flight_kernel
from wambat.planning.impulse_table import ImpulseTable, build_impulse_table
from wambat.planning.kernels import kernel
from wambat.planning.poses import FeasiblePoses
from wambat.planning.reuse import TableReuse, covers
from wambat.planning.settings import PlannerSettings
from wambat.planning.space_memo import SpaceMemo
from wambat.planning.task_table import TaskTable, build_task_table
from wambat.planning.types import PredictedObject
from wambat.prediction import task_test
from wambat.trajectory import Generator, IntervalUnion, StartState

__all__ = ["Extension", "StateSpace", "Strike"]

MAX_BISECTIONS = 40      # Illinois iterations at most (each halves the bracket or better)
TABLE_TOLERANCE = 1e-3   # [m/s] |‖v⁺‖ − v*| at which a tabulated root is accepted
COARSE_MARGIN = 0.2      # paper mode's coarse table: its range widened by 20 %
REUSE_MARGIN = 0.05      # tables kept for later cycles: widened by 5 % more
REFINE_HALF_WIDTHS = (0.01, 0.03, 0.1, 0.3)   # [rad/s] refine's brackets around ω1


def _cells_backend():
    """`cells_numba` when numba is installed, else the NumPy reference `cells`."""
    try:
        from wambat.planning import cells_numba
    except ImportError:  # pragma: no cover - numba is a dependency
        return cells_numpy
    return cells_numba


@cache
def _grid(lo: float, hi: float, samples: int) -> np.ndarray:
    """np.linspace(lo, hi, samples), made once per range (read-only: shared by the calls)."""
    grid = np.linspace(lo, hi, samples)
    grid.flags.writeable = False
    return grid


def _packed_table(table: TaskTable) -> tuple:
    """A task table as the compiled cells take it: (alpha, spin, speed, sight)."""
    c = np.ascontiguousarray
    return (c(table.alpha, float), c(table.spin, float), c(table.speed, float),
            float(table.sight))


@dataclass(frozen=True)
class Strike:
    """Impact and task test for a batch (K,) of states (Section 6 step 2(b)i-ii)."""

    valid: np.ndarray       # (K,) the impact happens and the flight reaches x = d_x
    dy: np.ndarray          # (K,) q_y − d_y at the crossing [m], NaN where not valid
    v_after: np.ndarray     # (K, 2) v_o⁺ [m/s]
    spin_after: np.ndarray  # (K,) ω_o⁺ [rad/s]
    crossing: np.ndarray    # (K, 2) q at the crossing [m]
    t_cross: np.ndarray     # (K,) time of flight to the crossing [s]


@dataclass(frozen=True)
class Extension:
    """Step 2's answer for K cells (pose index, ω2): found and ω1 where found."""

    pose: np.ndarray        # (K,) index into the poses
    omega2: np.ndarray      # (K,) [rad/s]
    found: np.ndarray       # (K,) bool
    omega1: np.ndarray      # (K,) [rad/s], NaN where not found
    reason: np.ndarray      # (K,) 0 found, 1 ω2 unreachable, 2 ω1 range empty, 3 no bracket


@dataclass(frozen=True, eq=False)
class StateSpace:
    """Everything fixed by one t*; build with `StateSpace.build`."""

    arm: Arm
    obj: ObjectConfig
    settings: PlannerSettings
    generator: Generator
    target: np.ndarray                     # d (2,) [m]
    predicted: PredictedObject
    poses: FeasiblePoses
    start: tuple[StartState, StartState]   # the joints at t_a
    tau: float                             # t* − t_a [s]
    limits: tuple[JointLimits, JointLimits]
    reach1: IntervalUnion                  # (m,) ω1 passing (58), (61)-(64) for each φ1
    reach2: IntervalUnion                  # (m,) ω2 passing (58), (61)-(64) for each φ2
    k1: np.ndarray                         # (m,) ∂u_bn/∂ω1 [m/rad], eq. (54)
    k2: np.ndarray                         # (m,) ∂u_bn/∂ω2
    u_on: np.ndarray                       # (m,) n̂ᵀ u_o⁻ [m/s]
    J: np.ndarray                          # (m, 2, 2) contact Jacobian, u_b = J ω, eq. (52)
    W: np.ndarray                          # (m, 2, 2) inverse inertia, (57) or arm-inclusive
    u_o: np.ndarray                        # (m, 2) the object's contact-point velocity [m/s]
    reuse: TableReuse | None = None        # task tables kept between cycles (`reuse.py`)
    memo: SpaceMemo | None = None          # impulse tables kept for equal inputs (`space_memo`)

    @classmethod
    def build(cls, arm: Arm, obj: ObjectConfig, settings: PlannerSettings,
              generator: Generator, target: np.ndarray, predicted: PredictedObject,
              poses: FeasiblePoses, start: tuple[StartState, StartState], tau: float,
              limits: tuple[JointLimits, JointLimits],
              reuse: TableReuse | None = None, compiled: bool = True,
              memo: SpaceMemo | None = None) -> StateSpace:
        """The space at t* for `poses` (the reachable sets by the generator; J, k of (54),
        u_o, n̂ᵀu_o and W of (57) by `space_numba.pose_terms` when numba is installed,
        compiled=False: the NumPy reference). `memo`: the planner's kept impulse tables."""
        m = poses.count
        reach = []
        for k in range(2):
            s = start[k]
            batch = StartState(angle=np.full(m, float(s.angle)),
                               velocity=np.full(m, float(s.velocity)),
                               acceleration=np.full(m, float(s.acceleration)))
            reach.append(generator.reachable_velocities(batch, tau, limits[k],
                                                        np.ascontiguousarray(poses.phi[:, k])))
        terms = kernel("space_numba") if compiled else None
        if terms is not None:             # the same terms in one compiled loop
            model = arm.planar
            J, kn, u_o, u_on, W = terms.pose_terms(
                poses.phi, poses.a, poses.side, poses.n, poses.r_o, model.l1, model.l2,
                model.phi_b, arm.face_offset, predicted.velocity, predicted.omega, obj.mass,
                obj.moment_of_inertia)
        else:
            J = arm.contact_jacobian(poses.phi, poses.a, poses.side, offset=arm.face_offset)
            kn = np.einsum("mi,mij->mj", poses.n, J)                     # n̂ᵀ J, eq. (54)
            u_o = predicted.velocity + predicted.omega * np.stack(
                [-poses.r_o[:, 1], poses.r_o[:, 0]], axis=-1)           # v_o + ω_o r_o⊥, eq. (2)
            u_on = np.sum(poses.n * u_o, axis=-1)
            W = inverse_inertia_object(obj.mass, obj.moment_of_inertia, poses.r_o)  # eq. (57)
        if settings.inertia == "arm":     # W_o + J M⁻¹ Jᵀ, eq. (56), drives' armature in M
            M = arm.mass_matrix(poses.phi) + np.diag(np.asarray(settings.armature, float))
            W = inverse_inertia_arm(obj.mass, obj.moment_of_inertia, poses.r_o, J, M)
        return cls(arm, obj, settings, generator, np.asarray(target, float), predicted, poses,
                   start, float(tau), limits, reach[0], reach[1], kn[:, 0], kn[:, 1],
                   u_on, J, W, u_o, reuse, memo)

    # ------------------------------------------------------------------ steps 1 and 2(a)
    def omega2_range(self) -> tuple[np.ndarray, np.ndarray]:
        """Step 1: hull (m,) of joint 2's reachable ω2 per pose; NaN where empty."""
        return self.reach2.bounds()

    def omega1_range(self, pose: np.ndarray, omega2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Step 2(a): [ζ_a, ζ_b] (K,) = hull of joint 1's reachable ω1 ∩ the impact condition."""
        lo, hi = self.reach1[pose].bounds() if pose.size else (np.empty(0), np.empty(0))
        return cells_numpy.impact_bracket(lo, hi, self.k1[pose], self.k2[pose],
                                          self.u_on[pose], omega2)

    # ------------------------------------------------------------------ step 2(b)
    def impact(self, pose: np.ndarray, omega: np.ndarray) -> BattedObject:
        """Impact (Section 2) for states (K,), ω (K, 2): eqs. (2), (52), (6), (7) with the
        per-pose W and J of `build` (the same steps as `object_after_impact`; the impulse by
        the compiled `impact_numba.impulses`, whose `impact` field is then None)."""
        P, o = self.poses, self.obj
        u_b = np.einsum("kij,kj->ki", self.J[pose], omega)              # eq. (52)
        impl = kernel("impact_numba")
        if impl is None:
            impact = solve_batch(self.W[pose], P.n[pose], self.u_o[pose] - u_b, o.friction,
                                 o.restitution)                          # eq. (2), Section 2
            impulse, valid = impact.impulse, impact.valid
        else:                     # the compiled twin: the impulse and validity only
            impact = None
            impulse, valid = impl.impulses(self.W[pose], P.n[pose], self.u_o[pose] - u_b,
                                           o.friction, o.restitution)
        v_plus, w_plus = object_after(self.predicted.velocity, self.predicted.omega, o.mass,
                                      o.moment_of_inertia, P.r_o[pose], impulse)
        return BattedObject(v=v_plus, omega=w_plus, valid=valid,
                            impact=impact)  # type: ignore[arg-type]

    @cached_property
    def impulses(self) -> ImpulseTable:
        """The per-pose impulse table (built on first use, once per t*; a kept one of the
        `memo` when an earlier space had the same W, n̂, μ, e)."""
        if self.memo is not None:
            return self.memo.impulse_table(self.W, self.poses.n, self.obj.friction,
                                           self.obj.restitution)
        return build_impulse_table(self.W, self.poses.n, self.obj.friction,
                                   self.obj.restitution)

    @cached_property
    def _pose_columns(self) -> np.ndarray:
        """The per-pose quantities as one (m, 17) array (`cells.pack_poses`; once per t*; in
        one compiled pass, `space_numba.pose_columns`, when numba is installed)."""
        P = self.poses
        impl = kernel("space_numba")
        if impl is not None:
            return impl.pose_columns(self.reach1.lo, self.reach1.hi, self.k1, self.k2,
                                     self.u_on, self.u_o, self.J, P.n, P.r_o)
        zeta_lo, zeta_hi = self.reach1.bounds()
        tangent = np.stack([P.n[:, 1], -P.n[:, 0]], axis=-1)          # t̂ × n̂ = 1
        return cells_numpy.pack_poses(zeta_lo, zeta_hi, self.k1, self.k2, self.u_on,
                                      self.u_o, self.J, P.n, tangent, P.r_o)

    @cached_property
    def _packed(self) -> tuple:
        """The per-pose arrays of `wambat.planning.cells` (built on first use, once per t*)."""
        c = np.ascontiguousarray
        pred, o = self.predicted, self.obj
        obj = (np.asarray(pred.velocity, float), float(pred.omega), float(o.mass),
               float(o.moment_of_inertia))
        return (self._pose_columns, c(self.reach1.lo), c(self.reach1.hi), c(self.reach2.lo),
                c(self.reach2.hi), c(self.impulses.unit_impulse), obj)

    def _exact_arguments(self) -> tuple | None:
        """The leading arguments of `strike_numba`'s kernels (P, W, obj, μ, e, p(t*), e_d,
        e_m, g, d, t_max), or None when they do not apply (a predictor other than "rk4", or
        no numba)."""
        if self.settings.predictor != "rk4" or not flight_kernel.available():
            return None
        pred, o = self.predicted, self.obj
        obj = np.array([pred.velocity[0], pred.velocity[1], pred.omega, o.mass,
                        o.moment_of_inertia], dtype=float)
        return (self._pose_columns, np.ascontiguousarray(self.W, float), obj,
                float(o.friction), float(o.restitution), np.asarray(pred.position, float),
                float(o.e_d), float(o.e_m), GRAVITY, self.target, float(self.settings.task_horizon))

    def _cells_tabulated(self, pose: np.ndarray, omega2: np.ndarray,
                         table: TaskTable | None) -> tuple[Extension, TaskTable]:
        """`extend(..., solve=False)` through the impulse and task tables in one compiled
        loop (`cells_numba`; `cells` without numba); the table built here when None."""
        impl = _cells_backend()
        P, r1lo, r1hi, r2lo, r2hi, unit, obj = self._packed
        n = self.settings.omega1_intervals
        kept = None
        if table is None and self.reuse is not None and impl is not cells_numpy:
            kept = self.reuse.kept("region", self.predicted.position)
            if kept is not None:      # one pass through a kept table, if it covers the cells
                answer, (lo, hi, top, any_valid) = impl.cells_with_ranges(
                    P, r1lo, r1hi, r2lo, r2hi, unit, obj, _packed_table(kept), pose, omega2, n)
                hit = not any_valid or covers(kept, (lo, hi), top)
                self.reuse.count(hit)
                if hit:
                    found, omega1, reason = answer
                    return Extension(pose=pose, omega2=omega2, found=found, omega1=omega1,
                                     reason=reason), kept
        cached = None
        if table is None and impl is not cells_numpy:   # the points' impacts kept
            (w_lo, w_hi, top, count), cached = impl.sample_ranges(
                P, r2lo, r2hi, unit, obj, pose, omega2, n, keep=True)
        elif table is None:
            w_lo, w_hi, top, count = impl.sample_ranges(P, r2lo, r2hi, unit, obj, pose,
                                                        omega2, n)
        if table is None:
            table = self._kept_or_built("region", (w_lo, w_hi) if count else (0.0, 0.0),
                                        top if count else 0.0, 0.0, counted=kept is None)
        packed_table = _packed_table(table)
        extra = {} if cached is None else {"cached": cached}
        found, omega1, reason = impl.feasible_cells(P, r1lo, r1hi, r2lo, r2hi, unit, obj,
                                                    packed_table, pose, omega2, n, **extra)
        return Extension(pose=pose, omega2=omega2, found=found, omega1=omega1,
                         reason=reason), table

    def _solve_tabulated(self, pose: np.ndarray, omega2: np.ndarray,
                         table: TaskTable) -> Extension:
        """`extend(..., table=table)` compiled: the bracket of step 2(b)ii and the Illinois
        iteration of 2(b)iii on the table's g (`cells_numba.solve_cells`)."""
        from wambat.planning import cells_numba

        P, r1lo, r1hi, r2lo, r2hi, unit, obj = self._packed
        packed_table = _packed_table(table)
        found, omega1, reason = cells_numba.solve_cells(
            P, r1lo, r1hi, r2lo, r2hi, unit, obj, packed_table, pose, omega2,
            self.settings.omega1_intervals, TABLE_TOLERANCE, MAX_BISECTIONS)
        return Extension(pose=pose, omega2=omega2, found=found, omega1=omega1, reason=reason)

    def _tabulated_impact(self, pose: np.ndarray, omega: np.ndarray) -> BattedObject:
        """The impacts for tabulated sign tests: by the impulse table when it is enabled."""
        if self.settings.impulse_table:    # Stronge's impulse is homogeneous in v⁻
            return self.impact_lookup(pose, omega, self.impulses)
        return self.impact(pose, omega)

    def impact_lookup(self, pose: np.ndarray, omega: np.ndarray,
                      table: ImpulseTable) -> BattedObject:
        """As `impact`, the impulse read from the per-pose `table` (for the sign tests of many
        cells); the returned `impact` field is None."""
        P, o = self.poses, self.obj
        v = self.u_o[pose] - np.einsum("kij,kj->ki", self.J[pose], omega)   # eqs. (2), (52)
        impulse, valid = table.impulse(pose, v)
        valid = valid & np.all(np.isfinite(impulse), axis=-1)
        v_plus, w_plus = object_after(self.predicted.velocity, self.predicted.omega, o.mass,
                                      o.moment_of_inertia, P.r_o[pose], impulse)
        return BattedObject(v=v_plus, omega=w_plus, valid=valid, impact=None)  # type: ignore

    def strike(self, pose: np.ndarray, omega: np.ndarray) -> Strike:
        """Impact and task test (step 2(b)i-ii) for states (K,), ω (K, 2)."""
        o, s = self.obj, self.settings
        hit = self.impact(pose, omega)
        v = np.where(hit.valid[:, None], hit.v, 0.0)
        w = np.where(hit.valid, hit.omega, 0.0)
        cross = task_test(self.predicted.position, v, w, o.e_d, o.e_m, self.target,
                          s.task_horizon, predictor=s.predictor, n_grid=s.task_grid)
        valid = hit.valid & cross.found
        return Strike(valid=valid, dy=np.where(valid, cross.dy, np.nan), v_after=hit.v,
                      spin_after=hit.omega, crossing=cross.p, t_cross=cross.t)

    def strike_one(self, pose: int, omega: np.ndarray) -> Strike:
        """`strike` for one state (pose, ω (2,)): for "rk4" by one compiled call
        (`strike_numba.strike_one`: the same impact and first crossing), else `strike`. Where
        the impact is not valid, crossing and time are NaN."""
        exact = self._exact_arguments()
        if exact is None:
            return self.strike(np.array([pose]), np.asarray(omega, float)[None, :])
        from wambat.planning import strike_numba

        P, W, obj, mu, e, p, e_d, e_m, g, d, t_max = exact
        out = strike_numba.strike_one(P, W, pose, obj, mu, e, p, e_d, e_m, g, d, t_max,
                                      self.settings.task_grid, float(omega[0]), float(omega[1]))
        valid = bool(out[0]) and np.isfinite(out[4])
        return Strike(valid=np.array([valid]),
                      dy=np.array([out[6] - d[1] if valid else np.nan]),
                      v_after=out[None, 1:3], spin_after=out[3:4], crossing=out[None, 5:7],
                      t_cross=out[4:5])

    def objective(self, pose: np.ndarray, omega: np.ndarray,
                  table: TaskTable | None = None) -> np.ndarray:
        """The sign test of (53) per state (K,): q_y − d_y [m] by the predictor (for "rk4"
        its compiled twin `flight_kernel.crossing_dy`, the same model (35) to 1e-6 m), or with
        a `table` its tabulated stand-in ‖v⁺‖ − v*(α, ω⁺) [m/s] (same sign)."""
        s, o = self.settings, self.obj
        if table is None and not (s.predictor == "rk4" and flight_kernel.available()):
            return self.strike(pose, omega).dy
        hit = self.impact(pose, omega) if table is None else self._tabulated_impact(pose, omega)
        if table is None:
            v = np.where(hit.valid[:, None], hit.v, 0.0)
            w = np.where(hit.valid, hit.omega, 0.0)
            dy = flight_kernel.crossing_dy(self.predicted.position, v, w, o.e_d, o.e_m,
                                           self.target, s.task_horizon)
            return np.where(hit.valid, dy, np.nan)
        return np.where(hit.valid, table.residual(hit.v, hit.omega), np.nan)

    def task_table(self, pose: np.ndarray, omega: np.ndarray, margin: float = 0.0,
                   hit: BattedObject | None = None) -> TaskTable:
        """The table of (53) over the spins and launch angles that the states (K,) produce
        (their impacts `hit` if already solved), widened by `margin` × their spread."""
        hit = self.impact(pose, omega) if hit is None else hit
        w = hit.omega[hit.valid]
        v = hit.v[hit.valid]
        spin = (float(w.min()), float(w.max())) if w.size else (0.0, 0.0)
        alpha = float(np.max(np.arctan2(v[:, 1], v[:, 0]))) if v.size else 0.0
        return self._table_over(spin, alpha, margin)

    def _table_over(self, spin: tuple[float, float], alpha: float, margin: float) -> TaskTable:
        """The task table over spins [spin] [rad/s] and launch angles up to `alpha` [rad],
        widened by `margin` × the spin spread and `margin` / 2 rad."""
        o, s = self.obj, self.settings
        spread = spin[1] - spin[0]
        spin = (spin[0] - margin * spread, spin[1] + margin * spread)
        return build_task_table(self.predicted.position, o.e_d, o.e_m, self.target,
                                s.predictor, s.task_horizon, s.task_grid, spin,
                                alpha + margin * 0.5, threads=s.table_threads)

    def _kept_or_built(self, kind: str, spin: tuple[float, float], alpha: float,
                       margin: float, counted: bool = True) -> TaskTable:
        """The task table for these ranges: a kept one (`reuse`) that covers them, else one
        built (widened by `REUSE_MARGIN` more when tables are kept, so that the next
        frame's slightly moved ranges still fall inside) and kept. counted=False: this
        lookup was counted already (region mode's one-pass try through a kept table)."""
        if self.reuse is None:
            return self._table_over(spin, alpha, margin)
        p = self.predicted.position
        kept = self.reuse.kept(kind, p)
        if kept is not None and not covers(kept, spin, alpha):
            kept = None
        if counted:
            self.reuse.count(kept is not None)
        if kept is not None:
            return kept
        table = self._table_over(spin, alpha, margin + REUSE_MARGIN)
        self.reuse.store(kind, p, table)
        return table

    def coarse_table(self, samples: int = 5, compiled: bool = True) -> TaskTable:
        """A table for every pose × `samples`² (ω1, ω2) over Ω1 × Ω2, widened by 20 % (the
        samples' impacts by the impulse table when it is enabled; their ranges in one
        compiled loop over the grid, `paper_numba.coarse_ranges`, unless compiled=False)."""
        m = self.poses.count
        g1 = _grid(*self.limits[0].velocity, samples)
        g2 = _grid(*self.limits[1].velocity, samples)
        if compiled and self.settings.impulse_table and _cells_backend() is not cells_numpy:
            from wambat.planning import paper_numba  # the grid not built: one compiled loop

            P, _, _, _, _, unit, obj = self._packed
            lo, hi, top, count = paper_numba.coarse_ranges(P, unit, obj, g1, g2)
            return self._kept_or_built("coarse", (lo, hi) if count else (0.0, 0.0),
                                       top if count else 0.0, COARSE_MARGIN)
        W1, W2 = np.meshgrid(g1, g2, indexing="ij")
        om = np.tile(np.stack([W1.ravel(), W2.ravel()], -1), (m, 1))
        pose = np.repeat(np.arange(m), W1.size)   # the range only: tabulated impacts serve
        return self.task_table(pose, om, margin=COARSE_MARGIN,
                               hit=self._tabulated_impact(pose, om))

    def refine(self, pose: int, omega2: float, omega1: float, compiled: bool = True) -> float:
        """ω1 solving (53) with the predictor itself near a tabulated root (NaN if none
        within the joint's reduced range): brackets widen from ±0.01 rad/s. For "rk4" in one
        compiled call (`strike_numba.refine_omega1`; compiled=False: the NumPy path below,
        the reference)."""
        exact = self._exact_arguments() if compiled else None
        if exact is not None:
            from wambat.planning import strike_numba

            P, W, obj, mu, e, p, e_d, e_m, g, d, t_max = exact
            return strike_numba.refine_omega1(P, W, pose, obj, mu, e, p, e_d, e_m, g, d, t_max,
                                              omega1, omega2, REFINE_HALF_WIDTHS,
                                              self.settings.task_tolerance, MAX_BISECTIONS)
        lo, hi = self.omega1_range(np.array([pose]), np.array([omega2]))
        if not lo[0] <= hi[0]:
            return float("nan")
        for half in REFINE_HALF_WIDTHS:
            a, b = max(lo[0], omega1 - half), min(hi[0], omega1 + half)
            f = self.objective(np.array([pose, pose]), np.array([[a, omega2], [b, omega2]]))
            if np.all(np.isfinite(f)) and np.sign(f[0]) != np.sign(f[1]):
                root = self._bisect(np.array([pose]), np.array([omega2]), np.array([a]),
                                    np.array([b]), f[:1].copy(), f[1:].copy())
                return float(root[0])
        return float("nan")

    def extend(self, pose: np.ndarray, omega2: np.ndarray, tabulate: bool = False,
               table: TaskTable | None = None, solve: bool = True,
               return_table: bool = False, compiled: bool = True):
        """Steps 2(a)-(b) for the cells (pose[i], omega2[i]), all at once.

        tabulate: answer the sign tests of (53) from a `TaskTable` built for these cells, or
        from `table` when given (the returned ω1 then solves the table's stand-in; `refine`
        solves the predictor's). solve=False decides feasibility by the bracket alone (the
        bisection of step 2(b)iii converges in every bracket of the continuous residual) and
        returns the bracket's linear-interpolation estimate of ω1. With a `table`, the
        impulse table and numba, both run compiled (`cells_numba`); without a table, solved,
        under "rk4" too (`strike_numba.solve_cells`); compiled=False: the NumPy path below,
        the reference. Returns an `Extension`, or (Extension, the table
        used) with return_table."""
        pose = np.asarray(pose, dtype=int).ravel()
        omega2 = np.asarray(omega2, dtype=float).ravel()
        if (not solve and self.settings.impulse_table and (tabulate or table is not None)
                and pose.size):
            ext, table = self._cells_tabulated(pose, omega2, table)
            return (ext, table) if return_table else ext
        if (solve and compiled and table is not None and self.settings.impulse_table
                and pose.size and _cells_backend() is not cells_numpy):
            ext = self._solve_tabulated(pose, omega2, table)
            return (ext, table) if return_table else ext
        K, n = pose.shape[0], self.settings.omega1_intervals
        exact = self._exact_arguments() if (solve and compiled and table is None
                                            and not tabulate and K) else None
        if exact is not None:       # step 2 with the predictor, compiled (`strike_numba`)
            from wambat.planning import strike_numba

            P, W, obj, mu, e, p, e_d, e_m, g, d, t_max = exact
            omega1, reason = strike_numba.solve_cells(
                P, W, obj, mu, e, p, e_d, e_m, g, d, t_max, (self.reach1.lo, self.reach1.hi),
                (self.reach2.lo, self.reach2.hi), pose, omega2, n,
                self.settings.task_tolerance, MAX_BISECTIONS)
            ext = Extension(pose=pose, omega2=omega2, found=reason == 0, omega1=omega1,
                            reason=reason)
            return (ext, table) if return_table else ext
        reason = np.zeros(K, dtype=int)
        ok2 = self.reach2[pose].contains(omega2) if K else np.zeros(0, bool)
        reason[~ok2] = 1
        lo, hi = self.omega1_range(pose, omega2)
        ok1 = ok2 & (lo <= hi)
        reason[ok2 & ~ok1] = 2
        cells = np.nonzero(ok1)[0]
        omega1 = np.full(K, np.nan)
        if cells.size:
            frac = np.linspace(0.0, 1.0, n + 1)
            w1 = lo[cells, None] + (hi[cells] - lo[cells])[:, None] * frac       # (C, n+1)
            pc = np.repeat(pose[cells], n + 1)
            w2 = np.repeat(omega2[cells], n + 1)
            om = np.stack([w1.ravel(), w2], axis=-1)
            if table is None and tabulate:      # one impact solve serves table and tests
                hit = self._tabulated_impact(pc, om)
                table = self.task_table(pc, om, hit=hit)
                dy = np.where(hit.valid, table.residual(hit.v, hit.omega), np.nan)
            else:
                dy = self.objective(pc, om, table)
            dy = dy.reshape(w1.shape)
            dy = np.where(self.reach1[pose[cells]].contains(w1.T).T, dy, np.nan)
            flip = ~np.isnan(dy[:, :-1]) & ~np.isnan(dy[:, 1:]) & (
                (np.sign(dy[:, :-1]) != np.sign(dy[:, 1:])) | (dy[:, :-1] == 0.0))
            has = flip.any(axis=1)
            reason[cells[~has]] = 3
            rows = np.nonzero(has)[0]
            first = np.argmax(flip[rows], axis=1)
            a, b = w1[rows, first], w1[rows, first + 1]
            fa, fb = dy[rows, first], dy[rows, first + 1]
            if solve:
                root = self._bisect(pose[cells[rows]], omega2[cells[rows]], a, b, fa, fb,
                                    table)
            else:
                with np.errstate(invalid="ignore", divide="ignore"):
                    root = a + (b - a) * fa / (fa - fb)
                root = np.where(np.isfinite(root), root, 0.5 * (a + b))
            omega1[cells[rows]] = root
            reason[cells[rows][~np.isfinite(root)]] = 3
        found = np.isfinite(omega1)
        ext = Extension(pose=pose, omega2=omega2, found=found, omega1=omega1, reason=reason)
        return (ext, table) if return_table else ext

    def _bisect(self, pose, omega2, a, b, fa, fb, table: TaskTable | None = None
                ) -> np.ndarray:
        """Illinois false position on the sign test over [a, b] per row (step 2(b)iii)."""
        tol = self.settings.task_tolerance if table is None else TABLE_TOLERANCE
        x = np.where(np.abs(fa) <= np.abs(fb), a, b)
        fx = np.where(np.abs(fa) <= np.abs(fb), fa, fb)
        active = np.abs(fx) > tol
        side = np.zeros(a.shape, dtype=int)
        for _ in range(MAX_BISECTIONS):
            if not active.any():
                break
            i = np.nonzero(active)[0]
            with np.errstate(divide="ignore", invalid="ignore"):
                c = b[i] - fb[i] * (b[i] - a[i]) / (fb[i] - fa[i])
            c = np.where(np.isfinite(c) & (c > np.minimum(a[i], b[i]))
                         & (c < np.maximum(a[i], b[i])), c, 0.5 * (a[i] + b[i]))
            fc = self.objective(pose[i], np.stack([c, omega2[i]], axis=-1), table)
            bad = np.isnan(fc)          # −inf (below the line of sight) is a valid sign
            left = np.sign(fc) == np.sign(fa[i])          # root in [c, b]
            a_new, fa_new = np.where(left, c, a[i]), np.where(left, fc, fa[i])
            b_new, fb_new = np.where(left, b[i], c), np.where(left, fb[i], fc)
            # Illinois: halve the stale end's value when the same end is kept twice
            fb_new = np.where(left & (side[i] == 1), 0.5 * fb_new, fb_new)
            fa_new = np.where(~left & (side[i] == -1), 0.5 * fa_new, fa_new)
            side[i] = np.where(left, 1, -1)
            a[i], fa[i], b[i], fb[i] = a_new, fa_new, b_new, fb_new
            x[i], fx[i] = c, fc
            active[i] = ~bad & (np.abs(fc) > tol)
            x[i[bad]] = np.nan
        return np.where(np.abs(fx) <= tol, x, np.nan)
