"""The task constraint (53) tabulated once per t*: which post-impact (v⁺, ω⁺) reach d.

Every cell of the region starts its post-impact flight from the same object centre p(t*) and
differs only in (v⁺, ω⁺) (the structure the issue names). For a launch angle α and spin ω the
flight passes d at one speed v*(α, ω) (the gravity drop at x = d_x falls with the speed, so
q_y − d_y rises through 0 there); a table of v* over a grid of (α, ω) needs a few hundred
flights from the chosen predictor, and each cell's sign of q_y − d_y is then the sign of
g = ‖v⁺‖ − v*(α, ω), read by bilinear interpolation. Below the line of sight to d no speed
reaches it (g = −∞ there).

For the "rk4" predictor v* is solved per (α, ω) in the compiled kernel
(`wambat.planning.flight_kernel.target_speeds`: a secant in 1/‖v‖² from the drag-free speed,
each row warm-started from the previous one, to |q_y − d_y| ≤ 1e-6 m; ≈ 3 flights per row
on the planner's tables, against the 10-speed scan and secant step of ≈ 9). For the other
predictors by scanning `SPEEDS` speeds in one batched task test, interpolating the first sign
change linearly in 1/‖v‖² (the drop is nearly linear in it), and one secant step with a
second batched test. The table answers the region's sign tests; the chosen state is then
solved with the predictor itself (`wambat.planning.states.StateSpace.refine`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wambat.planning import flight_kernel
from wambat.prediction import task_test

__all__ = ["TaskTable", "build_task_table"]

SPEEDS = np.geomspace(1.5, 20.0, 10)   # [m/s] speeds scanned per (α, ω)
ANGLES = 16                            # α samples above the line of sight
SPINS = 5                              # ω samples over the cells' range


@dataclass(frozen=True)
class TaskTable:
    """v*(α, ω) on a grid: alpha (A,) [rad], spin (S,) [rad/s], speed (A, S) [m/s] (inf: none)."""

    alpha: np.ndarray
    spin: np.ndarray
    speed: np.ndarray
    sight: float          # polar angle of d − p(t*) [rad]

    def residual(self, v: np.ndarray, w: np.ndarray) -> np.ndarray:
        """g = ‖v‖ − v*(α, ω) (K,) [m/s] for v (K, 2), w (K,); −inf below the line of sight,
        NaN where v_x ≤ 0 (never reaches d_x) or outside the table's spin range."""
        alpha = np.arctan2(v[:, 1], v[:, 0])
        speed = np.hypot(v[:, 0], v[:, 1])
        a = np.interp(alpha, self.alpha, np.arange(self.alpha.size))
        s = (np.interp(w, self.spin, np.arange(self.spin.size)) if self.spin.size > 1
             else np.zeros_like(w))
        i0 = np.clip(np.floor(a).astype(int), 0, self.alpha.size - 2)
        j0 = np.clip(np.floor(s).astype(int), 0, max(self.spin.size - 2, 0))
        fa, fs = a - i0, s - j0
        j1 = np.minimum(j0 + 1, self.spin.size - 1)
        T = self.speed
        with np.errstate(invalid="ignore"):
            star = ((1 - fa) * (1 - fs) * T[i0, j0] + fa * (1 - fs) * T[i0 + 1, j0]
                    + (1 - fa) * fs * T[i0, j1] + fa * fs * T[i0 + 1, j1])
        g = speed - star
        g = np.where(alpha <= self.sight, -np.inf, g)
        g = np.where(v[:, 0] <= 0.0, np.nan, g)
        inside = (w >= self.spin[0] - 1e-9) & (w <= self.spin[-1] + 1e-9)
        return np.where(inside & (alpha <= self.alpha[-1]), g, np.nan)


def _dy(p, v, w, e_d, e_m, d, predictor, horizon, n_grid) -> np.ndarray:
    """q_y − d_y of the flights by the predictor's own task test."""
    return task_test(p, v, w, e_d, e_m, d, horizon, predictor=predictor, n_grid=n_grid).dy


def build_task_table(p: np.ndarray, e_d: float, e_m: float, d: np.ndarray, predictor: str,
                     horizon: float, n_grid: int, spin_range: tuple[float, float],
                     alpha_max: float, threads: int = 1) -> TaskTable:
    """The table for flights from p (2,) [m] to d (2,) [m] over spins `spin_range` [rad/s]
    and launch angles from the line of sight to `alpha_max` [rad]; "rk4"'s v* on `threads`
    of numba's threads (`flight_kernel.target_speeds`: one spin's rows per chain)."""
    sight = math.atan2(d[1] - p[1], d[0] - p[0])
    top = max(alpha_max, sight + 1e-3)
    alpha = np.linspace(sight + 1e-4, min(top, math.pi / 2 - 1e-3), ANGLES)
    lo, hi = spin_range
    spin = np.linspace(lo, hi, SPINS) if hi > lo else np.array([lo])
    if predictor == "rk4" and flight_kernel.available():   # v* solved in the kernel
        A, S = np.meshgrid(alpha, spin, indexing="ij")               # (A, S)
        speed, _ = flight_kernel.target_speeds(p, A.ravel(), S.ravel(), e_d, e_m, d, horizon,
                                               stride=spin.size, threads=threads)
        return TaskTable(alpha=alpha, spin=spin, speed=speed.reshape(A.shape), sight=sight)
    A, S, V = np.meshgrid(alpha, spin, SPEEDS, indexing="ij")           # (A, S, n)
    v = np.stack([V * np.cos(A), V * np.sin(A)], axis=-1).reshape(-1, 2)
    dy = _dy(p, v, S.ravel(), e_d, e_m, d, predictor, horizon, n_grid).reshape(A.shape)
    ok = np.isfinite(dy[..., :-1]) & np.isfinite(dy[..., 1:]) & (dy[..., :-1] < 0) & (
        dy[..., 1:] >= 0)
    has = ok.any(axis=-1)
    k = np.argmax(ok, axis=-1)
    u = 1.0 / SPEEDS**2
    take = np.take_along_axis
    d0, d1 = take(dy, k[..., None], -1)[..., 0], take(dy, k[..., None] + 1, -1)[..., 0]
    u0, u1 = u[k], u[k + 1]
    with np.errstate(invalid="ignore", divide="ignore"):
        u_star = u0 + (u1 - u0) * d0 / (d0 - d1)
        speed = np.where(has, 1.0 / np.sqrt(u_star), np.inf)
    # one secant step in 1/‖v‖² from the interpolated speed
    rows = np.nonzero(has.ravel())[0]
    if rows.size:
        a_r, s_r = A[..., 0].ravel()[rows], S[..., 0].ravel()[rows]
        sp = speed.ravel()[rows]
        dy_s = _dy(p, np.stack([sp * np.cos(a_r), sp * np.sin(a_r)], -1), s_r, e_d, e_m, d,
                   predictor, horizon, n_grid)
        near_lo = dy_s < 0                     # the root lies between u_star and u1
        ua, da = np.where(near_lo, 1.0 / sp**2, u0.ravel()[rows]), np.where(
            near_lo, dy_s, d0.ravel()[rows])
        ub, db = np.where(near_lo, u1.ravel()[rows], 1.0 / sp**2), np.where(
            near_lo, d1.ravel()[rows], dy_s)
        with np.errstate(invalid="ignore", divide="ignore"):
            u2 = ua + (ub - ua) * da / (da - db)
        better = np.isfinite(u2) & np.isfinite(dy_s) & (u2 > 0)
        flat = speed.ravel()
        flat[rows] = np.where(better, 1.0 / np.sqrt(np.where(better, u2, 1.0)), sp)
        speed = flat.reshape(speed.shape)
    return TaskTable(alpha=alpha, spin=spin, speed=speed, sight=sight)
