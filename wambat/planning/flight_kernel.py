"""A compiled task test for many flights of eq. (35) from one point: the task table's flights.

`crossing_dy(p, v, w, e_d, e_m, d, t_max)` integrates each flight (x, y, v_x, v_y) under
gravity, drag and Magnus, v̇ = (0, −g) − e_d ‖v‖ v + e_m ω v⊥ (eq. 35), by classical RK4 with
a fixed step `STEP`, until x crosses d_x (or t_max), then solves x(t) = d_x on the cubic
Hermite interpolant of the last step (positions and velocities at both ends; Newton from the
linear guess) and returns q_y − d_y there (NaN where d_x is not reached). One compiled loop
over the flights (numba; the plain-Python fallback gives the same numbers, slowly).

A flight stops early (NaN) when d_x is provably out of reach before t_max: under (35) the
speed grows at most at g (d‖v‖/dt = −g v_y/‖v‖ − e_d ‖v‖² ≤ g), drag only slows v_x > 0,
and the Magnus term adds at most e_m |ω| ‖v‖ to v̇_x, so over the remaining τ
x ≤ x + max(v_x, 0) τ + ½ e_m |ω| (‖v‖ + g τ) τ²; with `REACH_MARGIN` to spare over the
integration error the result is the same as integrating on (the slow flights of the task
table's scan that fall short of d_x were most of its cost).

It is the same model as the "rk4" predictor of `wambat.prediction` (which steps at most
0.05 s with quintic Hermite output, ≈ 4 µm); the tests compare both with the reference
integrator (DOP853 of `simulate_reference`): this kernel 1e-7 m, the predictor 1e-5 m. The planner
uses it only for the task table's sign tests (`wambat.planning.task_table`) when its predictor
is "rk4"; every returned plan's crossing is solved with the predictor itself.
"""

from __future__ import annotations

import math

import numpy as np

from wambat.config import GRAVITY

try:
    import numba
except ImportError:  # pragma: no cover - numba is a dependency; the fallback is for safety
    numba = None  # type: ignore[assignment]

__all__ = ["STEP", "available", "crossing_dy", "scan_dy"]

STEP = 0.01           # [s] RK4 step: 1.5e-9 m from the reference (DOP853) at d, measured
NEWTON_STEPS = 6      # on the Hermite cubic of the crossing step
REACH_MARGIN = 0.01   # [m] kept between the bound on the reachable x and d_x (RK4 error ≪)


def available() -> bool:
    return numba is not None


def _accel(vx, vy, w, e_d, e_m, g):
    s = math.sqrt(vx * vx + vy * vy)
    return -e_d * s * vx - e_m * w * vy, -g - e_d * s * vy + e_m * w * vx   # eq. (35)


def _kernel(px, py, vx0, vy0, w, e_d, e_m, g, dx, dy, h, t_max, out, prune=True):
    for i in range(vx0.shape[0]):
        x, y, vx, vy = px, py, vx0[i], vy0[i]
        out[i] = math.nan
        t = 0.0
        while t < t_max:
            if prune and x < dx and e_d >= 0.0:     # d_x provably out of reach: stop (NaN)
                tau = t_max - t
                bound = math.sqrt(vx * vx + vy * vy) + g * tau     # speed ≤ s + g τ
                if x + max(vx, 0.0) * tau + 0.5 * e_m * abs(w[i]) * bound * tau * tau \
                        < dx - REACH_MARGIN:
                    break
            ax1, ay1 = _accel(vx, vy, w[i], e_d, e_m, g)
            ax2, ay2 = _accel(vx + 0.5 * h * ax1, vy + 0.5 * h * ay1, w[i], e_d, e_m, g)
            ax3, ay3 = _accel(vx + 0.5 * h * ax2, vy + 0.5 * h * ay2, w[i], e_d, e_m, g)
            ax4, ay4 = _accel(vx + h * ax3, vy + h * ay3, w[i], e_d, e_m, g)
            nx = x + h * (vx + h * (ax1 + ax2 + ax3) / 6.0)
            ny = y + h * (vy + h * (ay1 + ay2 + ay3) / 6.0)   # x + h v + h²/6 (k1+k2+k3)
            nvx = vx + h * (ax1 + 2 * ax2 + 2 * ax3 + ax4) / 6.0
            nvy = vy + h * (ay1 + 2 * ay2 + 2 * ay3 + ay4) / 6.0
            if (x - dx) * (nx - dx) <= 0.0 and nx != x:
                # cubic Hermite in u ∈ [0, 1] for x and y over this step
                u = (dx - x) / (nx - x)
                for _ in range(NEWTON_STEPS):
                    h00 = 2 * u**3 - 3 * u**2 + 1
                    h10 = u**3 - 2 * u**2 + u
                    h01 = -2 * u**3 + 3 * u**2
                    h11 = u**3 - u**2
                    f = h00 * x + h10 * h * vx + h01 * nx + h11 * h * nvx - dx
                    df = ((6 * u**2 - 6 * u) * x + (3 * u**2 - 4 * u + 1) * h * vx
                          + (-6 * u**2 + 6 * u) * nx + (3 * u**2 - 2 * u) * h * nvx)
                    if df == 0.0:
                        break
                    u = min(1.0, max(0.0, u - f / df))
                h00 = 2 * u**3 - 3 * u**2 + 1
                h10 = u**3 - 2 * u**2 + u
                h01 = -2 * u**3 + 3 * u**2
                h11 = u**3 - u**2
                if t + u * h <= t_max:
                    out[i] = h00 * y + h10 * h * vy + h01 * ny + h11 * h * nvy - dy
                break
            x, y, vx, vy = nx, ny, nvx, nvy
            t += h


def _scan(px, py, ca, sa, w, speeds, e_d, e_m, g, dx, dy, h, t_max, out):
    """Per direction r (cos α, sin α = ca[r], sa[r]; spin w[r]) the flights at `speeds` in
    order until the first pair with q_y − d_y < 0 then ≥ 0; later entries stay NaN."""
    vx, vy, wr, o = np.empty(1), np.empty(1), np.empty(1), np.empty(1)
    n = speeds.shape[0]
    for r in range(ca.shape[0]):
        for k in range(n):
            out[r, k] = math.nan
        wr[0] = w[r]
        for k in range(n):
            vx[0], vy[0] = speeds[k] * ca[r], speeds[k] * sa[r]
            _kernel(px, py, vx, vy, wr, e_d, e_m, g, dx, dy, h, t_max, o)
            out[r, k] = o[0]
            if k > 0 and out[r, k - 1] < 0.0 and o[0] >= 0.0:   # NaN compares False
                break


if numba is not None:
    _accel = numba.njit(cache=True, error_model="numpy", nogil=True)(_accel)
    _kernel = numba.njit(cache=True, error_model="numpy", nogil=True)(_kernel)
    _scan = numba.njit(cache=True, error_model="numpy", nogil=True)(_scan)


def scan_dy(p: np.ndarray, alpha: np.ndarray, w: np.ndarray, speeds: np.ndarray, e_d: float,
            e_m: float, d: np.ndarray, t_max: float, g: float = GRAVITY) -> np.ndarray:
    """q_y − d_y (R, n) [m] of the flights from p at launch angles alpha (R,) [rad], spins
    w (R,) at `speeds` (n,) [m/s] (increasing), each row computed only up to its first
    bracket of a root (dy < 0 then ≥ 0): the entries after it are NaN (the task table
    uses the first bracket alone, so it gets the numbers of `crossing_dy` on the full grid)."""
    alpha = np.asarray(alpha, dtype=float).ravel()
    out = np.empty((alpha.size, speeds.size))
    _scan(float(p[0]), float(p[1]), np.cos(alpha), np.sin(alpha),
          np.ascontiguousarray(np.broadcast_to(np.asarray(w, float).ravel(), alpha.shape)),
          np.ascontiguousarray(speeds, float), float(e_d), float(e_m), float(g), float(d[0]),
          float(d[1]), STEP, float(t_max), out)
    return out


def crossing_dy(p: np.ndarray, v: np.ndarray, w: np.ndarray, e_d: float, e_m: float,
                d: np.ndarray, t_max: float, g: float = GRAVITY) -> np.ndarray:
    """q_y − d_y (K,) [m] at the first x = d_x of the flights from p (2,) [m] with velocities
    v (K, 2) [m/s] and spins w (K,) [rad/s]; NaN where d_x is not reached within t_max [s]."""
    v = np.ascontiguousarray(v, dtype=float)
    w = np.ascontiguousarray(np.broadcast_to(np.asarray(w, dtype=float), v.shape[:1]))
    out = np.empty(v.shape[0])
    _kernel(float(p[0]), float(p[1]), np.ascontiguousarray(v[:, 0]),
            np.ascontiguousarray(v[:, 1]), w, float(e_d), float(e_m), float(g), float(d[0]),
            float(d[1]), STEP, float(t_max), out)
    return out
