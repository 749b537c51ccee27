"""The task test of Section 6, step 2(b)ii, vectorized over many predicted trajectories.

For each post-impact trajectory q(t), find the first time t in [0, t_max] at which q_x(t) = d_x
and report q_y(t) - d_y there: its sign says whether the target d lies below (+) or above (-)
the trajectory, which drives the bisection of the planner. A trajectory that never reaches
x = d_x within t_max is flagged (`found` False, NaN values), not an exception.

Method: q_x - d_x is sampled on a uniform grid of `n_grid` intervals over [0, t_max] to bracket
the first sign change, then refined by safeguarded Newton steps (derivative q̇_x = v_x from the
predictor; a step leaving the bracket is replaced by bisection) until |q_x - d_x| ≤ x_tol.
Works with every predictor of `wambat.prediction.predictors` (for RK4 it uses the dense output;
a predictor with a compiled `crossing`, RK4 under numba, runs this same search compiled).
Two crossings closer together than one grid interval can be missed (a trajectory that turns
back within t_max / n_grid); the default grid (64 intervals over ≤ 1 s) makes that irrelevant
for batted flights.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wambat.errors import InputError
from wambat.model.flight._inputs import flight_inputs
from wambat.model.flight.dynamics import GRAVITY
from wambat.prediction.predictors import check_horizon, get_predictor
from wambat.validate import finite_array

__all__ = ["Crossing", "task_test"]

DEFAULT_GRID = 64  # bracketing intervals over [0, t_max]
DEFAULT_X_TOL = 1e-10  # |q_x - d_x| at the returned time [m]
MAX_REFINE = 60  # Newton / bisection iterations (bisection alone needs ~40 for 1e-12 s)


@dataclass(frozen=True)
class Crossing:
    """Result of the task test for a batch (...) of trajectories.

    found: (...) bool, the trajectory reaches x = d_x within [0, t_max];
    t: (...) first crossing time [s] (NaN if not found);
    dy: (...) q_y(t) - d_y [m] (NaN if not found); sign: (...) int, sign of dy (0 if not found);
    p, v: (..., 2) predicted position and velocity at t (NaN if not found).
    """

    found: np.ndarray
    t: np.ndarray
    dy: np.ndarray
    sign: np.ndarray
    p: np.ndarray
    v: np.ndarray


def task_test(p0, v0, omega, e_d, e_m, d, t_max, predictor: str = "closed_form",
              g: float = GRAVITY, n_grid: int = DEFAULT_GRID,
              x_tol: float = DEFAULT_X_TOL) -> Crossing:
    """First crossing of x = d_x by each predicted trajectory and q_y - d_y there.

    p0, v0: (..., 2) post-impact state; omega, e_d, e_m: broadcastable to (...);
    d: (..., 2) target [m]; t_max: scalar or (...) in (0, MAX_HORIZON], search horizon [s];
    predictor: a key of `PREDICTORS`. Returns a `Crossing`.
    """
    fi = flight_inputs(p0, v0, omega, e_d, e_m)
    d = finite_array("d", d, shape=(2,))
    t_max = finite_array("t_max", t_max)
    if np.any(t_max <= 0.0):
        raise InputError(f"t_max = {t_max} must be > 0")
    check_horizon("t_max", t_max)
    if int(n_grid) < 1:
        raise InputError(f"n_grid = {n_grid!r} must be >= 1")
    batch = np.broadcast_shapes(fi.batch, d.shape[:-1], t_max.shape)
    fi = flight_inputs(*(np.broadcast_to(x, batch + x.shape[len(fi.batch):]) for x in
                         (fi.p0, fi.v0, fi.omega, fi.e_d, fi.e_m)))
    d_x = np.broadcast_to(d[..., 0], batch)
    d_y = np.broadcast_to(d[..., 1], batch)
    compiled = get_predictor(predictor).crossing
    if compiled is not None:   # the same grid and refinement, compiled (rk4_numba)
        hit = compiled(fi, d_x, np.broadcast_to(t_max, batch).astype(float), int(n_grid),
                       x_tol, MAX_REFINE, g)
        dy = hit.p[..., 1] - d_y
        return Crossing(found=hit.found, t=hit.t, dy=dy, p=hit.p, v=hit.v,
                        sign=np.where(hit.found, np.sign(dy), 0).astype(int))
    traj = get_predictor(predictor).evaluator(fi, np.broadcast_to(t_max, batch).astype(float), g)

    frac = np.linspace(0.0, 1.0, int(n_grid) + 1)
    if t_max.ndim == 0:  # one shared grid (K,): the fast path of every predictor
        grid = float(t_max) * frac
    else:
        grid = np.broadcast_to(t_max, batch)[..., None] * frac  # batch + (K,)
    f = traj(grid)[0][..., 0] - d_x[..., None]  # batch + (n_grid + 1,)
    f0, f1 = f[..., :-1], f[..., 1:]
    brackets = (f0 == 0.0) | (np.sign(f0) != np.sign(f1))
    found = np.any(brackets, axis=-1)
    first = np.argmax(brackets, axis=-1)[..., None]
    grid_b = np.broadcast_to(grid, f.shape)
    lo = np.take_along_axis(grid_b, first, axis=-1)[..., 0]
    hi = np.take_along_axis(grid_b, first + 1, axis=-1)[..., 0]
    f_lo = np.take_along_axis(f, first, axis=-1)[..., 0]

    t = np.where(f_lo == 0.0, lo, 0.5 * (lo + hi))
    for _ in range(MAX_REFINE):
        p, v = traj(t[..., None])
        ft = p[..., 0, 0] - d_x
        if np.all(~found | (np.abs(ft) <= x_tol)):
            break
        same = np.sign(ft) == np.sign(f_lo)  # the root lies in (t, hi)
        lo, f_lo = np.where(same, t, lo), np.where(same, ft, f_lo)
        hi = np.where(same, hi, t)
        vx = v[..., 0, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            newton = t - ft / vx
        inside = np.isfinite(newton) & (newton > lo) & (newton < hi)
        t = np.where(np.abs(ft) <= x_tol, t, np.where(inside, newton, 0.5 * (lo + hi)))
    p, v = traj(t[..., None])
    p, v = p[..., 0, :], v[..., 0, :]
    dy = p[..., 1] - d_y
    nan = np.nan
    return Crossing(
        found=found,
        t=np.where(found, t, nan),
        dy=np.where(found, dy, nan),
        sign=np.where(found, np.sign(dy), 0).astype(int),
        p=np.where(found[..., None], p, nan),
        v=np.where(found[..., None], v, nan),
    )
