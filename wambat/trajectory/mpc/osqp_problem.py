"""One OSQP problem of the swing QP, called the cheap way (`wambat.trajectory.mpc.qp`).

OSQP 1.x's Python wrapper copies its vectors and keeps bookkeeping for its derivatives on
every call (its cost per warm cycle: docs/trajectory-dynamics.md). `OsqpProblem` calls the wrapper's
extension object (`osqp.OSQP._solver`) directly for what a warm cycle does: new bounds, new
torque-row values, a warm start, a solve, ρ, eps and the convergence-test interval. With an
OSQP whose wrapper has no such object it uses the public calls, with the same results
(tested: `tests/trajectory/mpc/test_mpc.py`, the switch `direct`).
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numpy as np
import osqp
import scipy.sparse as sp

from wambat.trajectory.mpc import kernels as _mpc_jit
from wambat.trajectory.mpc.qp_types import QPStatus
from wambat.validate import non_negative

__all__ = ["OsqpProblem", "status"]

# what the warm cycle calls on OSQP 1.x's extension object (`osqp.OSQP._solver`)
_EXTENSION_CALLS = ("update_data_vec", "update_data_mat", "solve", "update_rho",
                    "update_settings", "get_settings", "info", "solution")


def status(info: Any) -> QPStatus:   # OSQP's info object (no type stubs)
    """The `QPStatus` of OSQP's info after a solve."""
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


class OsqpProblem:
    """OSQP set up once for min ½ zᵀPz s.t. l ≤ Az ≤ u (q = 0), then updated in place.

    `solver` is the `osqp.OSQP` object (for calls outside the warm cycle); `direct` whether
    the extension object is called (settable, for the test of the public calls).
    """

    def __init__(self, cost: sp.csc_matrix, a: sp.csc_matrix, lower: np.ndarray,
                 upper: np.ndarray, **settings: Any):
        self.solver = osqp.OSQP()
        self.solver.setup(cost, np.zeros(cost.shape[0]), a, lower, upper, **settings)
        self.infinity = float(self.solver.constant("OSQP_INFTY"))
        inner: Any = getattr(self.solver, "_solver", None)
        self.direct = inner is not None and all(hasattr(inner, n) for n in _EXTENSION_CALLS)
        self._info_fields = (tuple(k for k in type(inner.info).__dict__ if not k.startswith("_"))
                             if self.direct else ())
        self._check_every = int(settings.get("check_termination", 25))
        self._l, self._u = np.empty(a.shape[0]), np.empty(a.shape[0])   # clipped bounds

    def update_bounds(self, lower: np.ndarray, upper: np.ndarray) -> bool:
        """`osqp.OSQP.update(l=..., u=...)`: the same clipping to ±OSQP_INFTY, into buffers
        kept for it, then the extension's update. False (and OSQP untouched) when a row has
        l > u: OSQP would reject the update with a return code and go on solving the
        previous problem (found in review)."""
        if _mpc_jit.available():        # the same in one compiled pass
            if not _mpc_jit.clip_bounds(lower, upper, self.infinity, self._l, self._u):
                return False
        else:
            np.maximum(lower, -self.infinity, out=self._l)
            np.minimum(upper, self.infinity, out=self._u)
            if np.any(self._l > self._u):   # OSQP would keep the old bounds, silently
                return False
        if self.direct:
            self.solver._solver.update_data_vec(q=None, l=self._l, u=self._u)
        else:
            self.solver.update(l=self._l, u=self._u)
        return True

    def update_matrix(self, a_data: np.ndarray) -> None:
        """A's CSC values (same pattern): `osqp.OSQP.update(Ax=...)`, one refactorization."""
        if self.direct:
            self.solver._solver.update_data_mat(P_x=None, P_i=None, A_x=a_data, A_i=None)
        else:
            self.solver.update(Ax=a_data)

    def warm_start(self, x: np.ndarray, y: np.ndarray) -> None:
        """OSQP's primal and dual iterate."""
        self.solver.warm_start(x=x, y=y)

    def solve(self) -> SimpleNamespace:
        """`osqp.OSQP.solve(raise_error=False)`: (x, y, info) with x, y the solution and info
        a snapshot of OSQP's info fields, as the wrapper returns them (it also records them
        for its derivatives, not used here)."""
        if not self.direct:
            return self.solver.solve(raise_error=False)
        inner = self.solver._solver
        inner.solve()
        info = inner.info
        snapshot = SimpleNamespace(**{k: getattr(info, k) for k in self._info_fields})
        if snapshot.status_val == osqp.SolverStatus.OSQP_NON_CVX:
            snapshot.obj_val = np.nan
        solution = inner.solution
        return SimpleNamespace(x=solution.x, y=solution.y, info=snapshot)

    def rho(self) -> float:
        """OSQP's step size ρ now: the initial one, as adapted by the solves since."""
        inner = getattr(self.solver, "_solver", None)     # OSQP 1.x's extension object
        if inner is None or not hasattr(inner, "get_settings"):
            return float(self.solver.settings.rho)    # the wrapper does not see ρ adapt
        return float(inner.get_settings().rho)

    def set_rho(self, rho: float) -> None:
        """Set ρ (as `osqp.OSQP.update_settings(rho=rho)`: one refactorization)."""
        if self.direct:
            self.solver._solver.update_rho(float(rho))
        else:
            self.solver.update_settings(rho=float(rho))

    def _update_settings(self, **values: object) -> None:
        if not self.direct:
            self.solver.update_settings(**values)
            return
        settings = self.solver.settings      # the wrapper's settings object, then the
        for name, value in values.items():   # extension's update
            setattr(settings, name, value)
        self.solver._solver.update_settings(settings)

    def set_eps(self, eps: float) -> None:
        """eps_abs = eps_rel = eps (as `osqp.OSQP.update_settings(eps_abs=, eps_rel=)`)."""
        self._update_settings(eps_abs=eps, eps_rel=eps)

    def set_check_every(self, every: int) -> None:
        """OSQP's check_termination (iterations between convergence tests), if changed."""
        if every != self._check_every:
            self._check_every = every
            self._update_settings(check_termination=every)

    def set_time_limit(self, seconds: float) -> None:
        """OSQP's time budget per solve from now on [s] (0: none)."""
        seconds = non_negative("time_limit", seconds)
        self.solver.update_settings(time_limit=float(seconds) if seconds > 0 else 1e10)
