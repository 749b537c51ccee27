"""Algorithm 1 line 7's first batting time, compiled (numba, cache=True): where the predicted
flight reaches x = batting_x.

`Planner.initial_t_star` samples the incoming predictor at `SAMPLES` times over the task
horizon and interpolates the first sign change of x(t) − batting_x linearly. For the "rk4"
predictor those samples are the compiled RK4 of (35) (`wambat.model.flight.rk4_numba`: the
same node grid n = ⌈t_max / 0.05 s⌉, the same steps and quintic Hermite output, called here
as the predictor calls them), so `samples` gives the reference's numbers bit for bit without
the predictor's input checks and its NumPy arrays (the cycle's entry has checked the
estimate). The caller does the interpolation, in the reference's own expression.
Units: m, m/s, rad/s, s.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from wambat.model.flight import rk4_numba
from wambat.model.flight.rk4 import DEFAULT_MAX_STEP

__all__ = ["first_reach"]


@njit(cache=True, error_model="numpy")
def _first_reach(px, py, vx, vy, w, e_d, e_m, g, times, h, n, line, out):
    """out = (i, dx_i, dx_{i+1}) of the first sign change of x − line between samples i and
    i + 1 of `times`; returns 0 found, 1 none, 2 a non-finite sample, 3 past the line and
    moving away (dx_0 ≤ 0, dx_1 < dx_0)."""
    nodes = np.empty((n + 1, 6))
    rk4_numba._store(nodes, 0, px, py, vx, vy, w, e_d, e_m, g)
    for j in range(n):
        rk4_numba._advance(nodes, j, h, w, e_d, e_m, g)
    T = times.shape[0]
    dx = np.empty(T)
    for q in range(T):
        k, s = rk4_numba._local(times[q], h, n)
        x = rk4_numba._hermite(nodes, k, s, h, 0)[0]
        y = rk4_numba._hermite(nodes, k, s, h, 1)[0]
        if not (math.isfinite(x) and math.isfinite(y)):
            return 2
        dx[q] = x - line
    if dx[0] <= 0.0 and dx[1] < dx[0]:
        return 3
    for q in range(T - 1):
        if rk4_numba._sign(dx[q]) != rk4_numba._sign(dx[q + 1]):
            out[0], out[1], out[2] = q, dx[q], dx[q + 1]
            return 0
    return 1


def first_reach(p: np.ndarray, v: np.ndarray, w: float, e_d: float, e_m: float, g: float,
                times: np.ndarray, line: float) -> tuple[int, int, float, float]:
    """(status, i, dx_i, dx_{i+1}) of the RK4 predictor's flight from p, v (2,) [m, m/s] with
    spin w [rad/s], sampled at `times` (T,) ≥ 0 [s] (increasing, T ≥ 2; the last the
    horizon): status 0 the first sign change of x − line [m] lies between samples i and
    i + 1 (dx = x − line there), 1 none, 2 a sample is not finite, 3 already past the line
    and moving away from it."""
    t_max = float(times[-1])
    n = max(1, math.ceil(t_max / DEFAULT_MAX_STEP))
    out = np.zeros(3)
    status = _first_reach(float(p[0]), float(p[1]), float(v[0]), float(v[1]), float(w),
                          float(e_d), float(e_m), float(g), times, np.float64(t_max) / n, n,
                          float(line), out)
    return int(status), int(out[0]), float(out[1]), float(out[2])
