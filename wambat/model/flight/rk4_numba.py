"""The compiled twin of `wambat.model.flight.rk4`: RK4 of eq. (35), one compiled loop per batch.

The same scheme as the NumPy reference, operation for operation: the acceleration of eq. (35),
v̇ = (0, −g) − e_d ‖v‖ v + e_m ω v⊥ with v⊥ = (−v_y, v_x) (eq. 34), the classical RK4 step of
`rk4.rk4_step`, the same node grid (n = ⌈max t_end / max_step⌉ steps of h = t_end / n for
every start state of a batch) and the same quintic Hermite interpolant of (p, v, a) between
nodes; the results agree with `rk4.py` to rounding (tests/model/flight/test_rk4_numba.py).

- `integrate(fi, t_end, max_step, g)`: the nodes, as `rk4.integrate` (a `DenseTrajectory`);
- `rk4(p0, v0, omega, e_d, e_m, t, ...)`: the prediction at times t, as `rk4.rk4`;
- `first_crossing(fi, d_x, d_y, t_max, n_grid, ...)`: the first x = d_x of each flight, the
  task test of `wambat.prediction.crossing` for this predictor (the same bracketing grid of
  `n_grid` intervals over [0, t_max] and the same safeguarded Newton refinement on the
  interpolant), integrating each flight only up to its crossing. With `prune` a flight stops
  (not found) once d_x is provably out of reach before t_max: under (35) the speed grows at
  most at g (d‖v‖/dt = −g v_y/‖v‖ − e_d ‖v‖² ≤ g), drag only slows v_x > 0 and the Magnus
  term adds at most e_m |ω| ‖v‖ to v̇_x, so over the remaining τ
  x ≤ x + max(v_x, 0) τ + ½ e_m |ω| (‖v‖ + g τ) τ²; `REACH_MARGIN` covers the RK4 error.

Compiled on first use and cached on disk (`cache=True`); without numba the same functions
run as plain Python (same numbers, slowly). `error_model="numpy"`: no exception in a loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from wambat.model.flight._inputs import FlightInputs, broadcast_inputs
from wambat.model.flight.dynamics import GRAVITY
from wambat.model.flight.rk4 import (
    DEFAULT_MAX_STEP,
    DenseTrajectory,
    prediction_inputs,
)

try:
    import numba
except ImportError:  # pragma: no cover - numba is a dependency; the fallback is for safety
    numba = None  # type: ignore[assignment]

__all__ = ["REACH_MARGIN", "FirstCrossing", "available", "first_crossing", "integrate", "rk4"]

REACH_MARGIN = 0.01   # [m] kept between the bound on the reachable x and d_x (RK4 error ≪)
_P, _V, _A = 0, 2, 4  # columns of a node row: p (x, y), v (x, y), a (x, y)


def available() -> bool:
    """True when numba imports (the kernels are compiled); False: plain Python."""
    return numba is not None


def _accel(vx, vy, w, e_d, e_m, g):
    """v̇ of eq. (35) for one velocity (vx, vy) [m/s], spin w [rad/s]; (ax, ay) [m/s²]."""
    drag = e_d * math.hypot(vx, vy)
    lift = e_m * w
    return -drag * vx - lift * vy, -g - drag * vy + lift * vx   # eq. (35), v⊥ = (−v_y, v_x)


def _step(px, py, vx, vy, ax, ay, h, w, e_d, e_m, g):
    """One RK4 step of ṗ = v, v̇ = (35) over h from (p, v, a = v̇); as `rk4.rk4_step`."""
    half = 0.5 * h
    v2x, v2y = vx + half * ax, vy + half * ay
    k2x, k2y = _accel(v2x, v2y, w, e_d, e_m, g)
    v3x, v3y = vx + half * k2x, vy + half * k2y
    k3x, k3y = _accel(v3x, v3y, w, e_d, e_m, g)
    v4x, v4y = vx + h * k3x, vy + h * k3y
    k4x, k4y = _accel(v4x, v4y, w, e_d, e_m, g)
    sixth = h / 6.0
    px = px + sixth * (vx + 2.0 * v2x + 2.0 * v3x + v4x)   # ṗ = v at the four stages
    py = py + sixth * (vy + 2.0 * v2y + 2.0 * v3y + v4y)
    return (px, py, vx + sixth * (ax + 2.0 * k2x + 2.0 * k3x + k4x),
            vy + sixth * (ay + 2.0 * k2y + 2.0 * k3y + k4y))


def _store(nodes, j, px, py, vx, vy, w, e_d, e_m, g):
    """Node j of a flight: p, v and a = (35) at v."""
    ax, ay = _accel(vx, vy, w, e_d, e_m, g)
    nodes[j, 0], nodes[j, 1], nodes[j, 2], nodes[j, 3], nodes[j, 4], nodes[j, 5] = (
        px, py, vx, vy, ax, ay)


def _advance(nodes, j, h, w, e_d, e_m, g):
    """Node j + 1 from node j by one step h."""
    px, py, vx, vy = _step(nodes[j, 0], nodes[j, 1], nodes[j, 2], nodes[j, 3], nodes[j, 4],
                           nodes[j, 5], h, w, e_d, e_m, g)
    _store(nodes, j + 1, px, py, vx, vy, w, e_d, e_m, g)


def _nodes(p0, v0, w, e_d, e_m, h, g, out):
    """RK4 nodes (N, n + 1, 6) of N flights with steps h (N,); as `rk4.integrate`."""
    for i in range(out.shape[0]):
        _store(out[i], 0, p0[i, 0], p0[i, 1], v0[i, 0], v0[i, 1], w[i], e_d[i], e_m[i], g)
        for j in range(out.shape[1] - 1):
            _advance(out[i], j, h[i], w[i], e_d[i], e_m[i], g)


def _hermite(nodes, k, s, h, c):
    """Coordinate c (0: x, 1: y) of the quintic Hermite interpolant on step k of length h at
    local time s ∈ [0, 1]: (position, velocity); the operations of `rk4._hermite`."""
    s2 = s * s
    s3 = s2 * s
    s4 = s2 * s2
    s5 = s3 * s2
    p0, v0, a0 = nodes[k, _P + c], nodes[k, _V + c], nodes[k, _A + c]
    p1, v1, a1 = nodes[k + 1, _P + c], nodes[k + 1, _V + c], nodes[k + 1, _A + c]
    b_v0 = s - 6 * s3 + 8 * s4 - 3 * s5
    b_a0 = 0.5 * s2 - 1.5 * s3 + 1.5 * s4 - 0.5 * s5
    b_p1 = 10 * s3 - 15 * s4 + 6 * s5
    b_v1 = -4 * s3 + 7 * s4 - 3 * s5
    b_a1 = 0.5 * s3 - s4 + 0.5 * s5
    dp = p1 - p0
    p = p0 + dp * b_p1 + h * (v0 * b_v0 + v1 * b_v1) + (h * h) * (a0 * b_a0 + a1 * b_a1)
    d_v0 = 1 - 18 * s2 + 32 * s3 - 15 * s4
    d_a0 = s - 4.5 * s2 + 6 * s3 - 2.5 * s4
    d_p1 = 30 * s2 - 60 * s3 + 30 * s4
    d_v1 = -12 * s2 + 28 * s3 - 15 * s4
    d_a1 = 1.5 * s2 - 4 * s3 + 2.5 * s4
    inv_h = 1.0 / h if h > 0.0 else 0.0
    return p, v0 * d_v0 + v1 * d_v1 + dp * (d_p1 * inv_h) + h * (a0 * d_a0 + a1 * d_a1)


def _local(t, h, n):
    """Step index k and local time s of time t on n steps of h (s = 0 where h = 0)."""
    safe_h = h if h > 0.0 else 1.0
    k = min(max(math.floor(t / safe_h), 0), n - 1)
    return k, (t / safe_h - k if h > 0.0 else 0.0)


def _evaluate(nodes, h, t, out):
    """p, v (N, K, 4) at times t (N, K) of flights with nodes (N, n + 1, 6), steps h (N,)."""
    n = nodes.shape[1] - 1
    for i in range(t.shape[0]):
        for q in range(t.shape[1]):
            k, s = _local(t[i, q], h[i], n)
            out[i, q, 0], out[i, q, 2] = _hermite(nodes[i], k, s, h[i], 0)
            out[i, q, 1], out[i, q, 3] = _hermite(nodes[i], k, s, h[i], 1)


def _sign(x):
    """np.sign: −1, 0, 1, NaN for NaN."""
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else (0.0 if x == 0.0 else math.nan))


def _out_of_reach(nodes, j, t, w, e_m, g, dx, t_max):
    """True when x stays below d_x − REACH_MARGIN over [t, t_max] from node j (bound above)."""
    x, vx, vy = nodes[j, 0], nodes[j, 2], nodes[j, 3]
    tau = t_max - t
    bound = math.sqrt(vx * vx + vy * vy) + g * tau     # speed ≤ ‖v‖ + g τ
    return x + max(vx, 0.0) * tau + 0.5 * e_m * abs(w) * bound * tau * tau < dx - REACH_MARGIN


def _crossing(nodes, px, py, vx, vy, w, e_d, e_m, g, h, dx, t_max, n_grid, x_tol, max_refine,
              prune, out):
    """First x = d_x of one flight on the grid of n_grid intervals over [0, t_max], refined as
    `wambat.prediction.crossing.task_test` does; out = (t, px, py, vx, vy), NaN if none."""
    for c in range(5):
        out[c] = math.nan
    n = nodes.shape[0] - 1
    _store(nodes, 0, px, py, vx, vy, w, e_d, e_m, g)
    done = 0                                   # nodes 0..done are integrated
    prune = prune and px < dx and e_d >= 0.0   # all grid values below d_x until a bracket
    frac = 1.0 / n_grid
    lo, f_lo, hi = 0.0, 0.0, 0.0
    found = False
    t_prev = f_prev = 0.0
    for q in range(n_grid + 1):
        t_q = t_max * (q * frac) if q < n_grid else t_max * 1.0   # np.linspace's grid
        k, s = _local(t_q, h, n)
        while done < k + 1:
            if prune and _out_of_reach(nodes, done, done * h, w, e_m, g, dx, t_max):
                return
            _advance(nodes, done, h, w, e_d, e_m, g)
            done += 1
        f_q = _hermite(nodes, k, s, h, 0)[0] - dx
        if q > 0 and (f_prev == 0.0 or _sign(f_prev) != _sign(f_q)):
            lo, f_lo, hi, found = t_prev, f_prev, t_q, True
            break
        t_prev, f_prev = t_q, f_q
    if not found:
        return
    t = lo if f_lo == 0.0 else 0.5 * (lo + hi)
    for _ in range(max_refine):
        k, s = _local(t, h, n)
        x, v = _hermite(nodes, k, s, h, 0)
        f_t = x - dx
        if abs(f_t) <= x_tol:
            break
        if _sign(f_t) == _sign(f_lo):          # the root lies in (t, hi)
            lo, f_lo = t, f_t
        else:
            hi = t
        newton = t - f_t / v if v != 0.0 else math.nan
        inside = math.isfinite(newton) and lo < newton < hi
        t = newton if inside else 0.5 * (lo + hi)
    k, s = _local(t, h, n)
    out[1], out[3] = _hermite(nodes, k, s, h, 0)
    out[2], out[4] = _hermite(nodes, k, s, h, 1)
    out[0] = t


def _crossings(p0, v0, w, e_d, e_m, g, h, dx, t_max, n, n_grid, x_tol, max_refine, prune,
               out):
    """`_crossing` for N flights (one scratch node array, n steps); out (N, 5)."""
    nodes = np.empty((n + 1, 6))
    for i in range(out.shape[0]):
        _crossing(nodes, p0[i, 0], p0[i, 1], v0[i, 0], v0[i, 1], w[i], e_d[i], e_m[i], g, h[i],
                  dx[i], t_max[i], n_grid, x_tol, max_refine, prune, out[i])


if numba is not None:
    _jit = numba.njit(cache=True, error_model="numpy", nogil=True)
    _accel, _step, _store, _advance, _nodes, _hermite, _local, _evaluate = (
        _jit(f) for f in (_accel, _step, _store, _advance, _nodes, _hermite, _local, _evaluate))
    _sign, _out_of_reach, _crossing, _crossings = (
        _jit(f) for f in (_sign, _out_of_reach, _crossing, _crossings))


def _flat(x: np.ndarray, tail: tuple[int, ...] = ()) -> np.ndarray:
    return np.ascontiguousarray(np.reshape(x, (-1,) + tail), dtype=float)


def _node_array(fi: FlightInputs, t_end: np.ndarray, max_step: float, g: float):
    """Steps h (N,) and nodes (N, n + 1, 6) of the flattened batch; as `rk4.integrate`."""
    n = max(1, math.ceil(float(np.max(t_end, initial=0.0)) / max_step))
    h = _flat(t_end / n)
    nodes = np.empty((h.size, n + 1, 6))
    _nodes(_flat(fi.p0, (2,)), _flat(fi.v0, (2,)), _flat(fi.omega), _flat(fi.e_d),
           _flat(fi.e_m), h, float(g), nodes)
    return h, nodes


def integrate(fi: FlightInputs, t_end: np.ndarray, max_step: float, g: float) -> DenseTrajectory:
    """RK4 nodes of every start state of `fi` over [0, t_end] (batch, ≥ 0); no validation.
    The twin of `rk4.integrate` (same nodes to rounding), as a `DenseTrajectory`."""
    h, nodes = _node_array(fi, t_end, max_step, g)
    shape = fi.batch + (nodes.shape[1], 2)
    return DenseTrajectory(h=h.reshape(fi.batch), p=nodes[..., 0:2].reshape(shape),
                           v=nodes[..., 2:4].reshape(shape), a=nodes[..., 4:6].reshape(shape))


def rk4(p0: ArrayLike, v0: ArrayLike, omega: ArrayLike, e_d: ArrayLike, e_m: ArrayLike,
        t: ArrayLike, g: float = GRAVITY, max_step: float = DEFAULT_MAX_STEP
        ) -> tuple[np.ndarray, np.ndarray]:
    """Predict the flight by RK4 of (35), compiled: the interface and checks of `rk4.rk4`.

    t: (T,) or broadcastable to (..., T), t ≥ 0 [s]. Returns p, v of shape (..., T, 2).
    """
    fi, t, t_end, max_step = prediction_inputs(p0, v0, omega, e_d, e_m, t, max_step)
    batch = fi.batch
    h, nodes = _node_array(fi, t_end, max_step, g)
    times = _flat(np.broadcast_to(t, batch + t.shape[-1:]), t.shape[-1:])
    out = np.empty(times.shape + (4,))
    _evaluate(nodes, h, times, out)
    out = out.reshape(batch + t.shape[-1:] + (4,))
    return out[..., 0:2], out[..., 2:4]


@dataclass(frozen=True)
class FirstCrossing:
    """The first x = d_x of a batch (...) of flights: t (...) [s], p, v (..., 2) [m, m/s]
    there; NaN where d_x is not crossed within [0, t_max]."""

    t: np.ndarray
    p: np.ndarray
    v: np.ndarray

    @property
    def found(self) -> np.ndarray:
        return np.isfinite(self.t)


def first_crossing(fi: FlightInputs, d_x: ArrayLike, t_max: ArrayLike, n_grid: int,
                   x_tol: float, max_refine: int, g: float = GRAVITY,
                   max_step: float = DEFAULT_MAX_STEP, prune: bool = False) -> FirstCrossing:
    """First crossing of x = d_x [m] (batch-broadcastable) within t_max [s] (> 0) of the RK4
    flights of `fi` (validated inputs): brackets on n_grid intervals of [0, t_max], then
    Newton/bisection on the interpolant to |x − d_x| ≤ x_tol [m], at most max_refine
    iterations.
    prune: stop flights that provably cannot reach d_x (same results, fewer steps)."""
    d_x, t_max = np.asarray(d_x, dtype=float), np.asarray(t_max, dtype=float)
    batch = fi.batch
    if d_x.shape != batch or t_max.shape != batch:
        batch = np.broadcast_shapes(batch, d_x.shape, t_max.shape)
        d_x, t_max = np.broadcast_to(d_x, batch), np.broadcast_to(t_max, batch)
    if batch != fi.batch:
        fi = broadcast_inputs(*(np.broadcast_to(x, batch + x.shape[len(fi.batch):])
                                for x in (fi.p0, fi.v0, fi.omega, fi.e_d, fi.e_m)))
    n = max(1, math.ceil(float(np.max(t_max, initial=0.0)) / max_step))
    flat = np.empty((math.prod(batch), 5))
    _crossings(_flat(fi.p0, (2,)), _flat(fi.v0, (2,)), _flat(fi.omega), _flat(fi.e_d),
               _flat(fi.e_m), float(g), _flat(t_max / n), _flat(d_x), _flat(t_max), n,
               int(n_grid), float(x_tol), int(max_refine), bool(prune), flat)
    out = flat.reshape(batch + (5,))
    return FirstCrossing(t=out[..., 0], p=out[..., 1:3], v=out[..., 3:5])
