"""The planner's compiled flights of eq. (35): sign tests of (53) and the task table's v*.

Both run the RK4 predictor's own integrator, `wambat.model.flight.rk4_numba` (the compiled
twin of `wambat.model.flight.rk4`: same steps, same quintic interpolant, same first-crossing
search as the task test), so a sign the planner tabulates or bisects is the sign its final
check under the "rk4" predictor finds (one integrator, not two). The flights stop early once
d_x is provably out of reach (`rk4_numba.first_crossing`'s `prune`; the same results).

- `crossing_dy(p, v, w, e_d, e_m, d, t_max)`: q_y − d_y at the first x = d_x of K flights
  from one point (NaN where d_x is not reached within t_max);
- `predict_one(p, v, w, e_d, e_m, t)`: the incoming flight to t* (`Planner.predict`), the
  "rk4" predictor's numbers without its checks; `predict_decaying(p, v, w, rate, ...)` the
  same flight with the spin of the Magnus term decaying, ω_o(s) = w e^{−rate·s}, each RK4
  stage at its own time (used only for a non-zero rate: rate 0 is `predict_one`);
- `target_speeds(p, alpha, w, e_d, e_m, d, t_max)`: per launch angle α and spin ω the speed
  v* whose flight passes d (q_y − d_y = 0), by a safeguarded secant in u = 1/‖v‖² started
  from the drag-free speed of eq. (32), y = x tan α − g x² / (2 ‖v‖² cos² α), i.e.
  q_y − d_y ≈ Δx tan α − Δy − (g Δx² / (2 cos² α)) u (its slope is the last resort step);
  each row's start is the drag-free speed scaled by v*/v_free of the same spin at the
  previous angle (the roots vary smoothly over the table); the first step's slope is the
  chord from u = 0, where every flight is the straight line (q_y − d_y = Δx tan α − Δy for
  any drag and spin). Illinois false position once a sign change is bracketed.
  A flight that does not reach d_x counts as too slow but is never a bracket's end (no root
  between a flight that falls short of d_x within t_max and one that passes above d); such a
  bracket is halved `NO_CROSSING_HALVINGS` times for a flight below d before 'none'.
  `threads` > 1 solves each spin's rows as a chain of its own on numba's threads (a row
  after one without a root then starts from its own chain's last root; docs/planner.md,
  session 9: no gain measured at load 8-11, so the planner's default stays 1).
"""

from __future__ import annotations

import math

import numpy as np

from wambat.config import GRAVITY
from wambat.model.flight import rk4_numba
from wambat.model.flight.rk4 import DEFAULT_MAX_STEP
from wambat.prediction.crossing import DEFAULT_X_TOL, MAX_REFINE

# imported for its side effect: it loads TBB before numba picks its threading layer
from wambat.trajectory.quartic import reachable_numba  # noqa: F401

__all__ = ["DY_TOL", "MAX_FLIGHTS", "NO_CROSSING_HALVINGS", "SPEED_RANGE", "available",
           "crossing_dy", "predict_decaying", "predict_one", "target_speeds"]

SPEED_RANGE = (1.5, 20.0)   # [m/s] speeds v* is searched in (a batted flight's)
DY_TOL = 1e-6               # [m] |q_y − d_y| at which v* is accepted (≈ 5e-6 m/s in speed)
U_TOL = 1e-12               # relative width in u = 1/‖v‖² at which a bracket is closed
MAX_FLIGHTS = 14            # flights per (α, ω) at most
GROWTH = 4.0                # an unbracketed secant step changes u by this factor at most
NO_CROSSING_HALVINGS = 6    # halvings of a bracket between a flight that misses d_x and one
                            # above d before 'none' (the bracket to 1/64 of its width in u)


def available() -> bool:
    """True when the kernels are compiled (numba imports)."""
    return rk4_numba.available()


def _steps(t_max: float) -> int:
    return max(1, math.ceil(t_max / DEFAULT_MAX_STEP))   # the predictor's node grid


def _dy_at(nodes, px, py, speed, ca, sa, w, e_d, e_m, g, h, dx, dy, t_max, n, out):
    """q_y − d_y of one flight at `speed` along (cos α, sin α) = (ca, sa); NaN: no crossing."""
    rk4_numba._crossing(nodes, px, py, speed * ca, speed * sa, w, e_d, e_m, g, h, dx, t_max, n,
                        DEFAULT_X_TOL, MAX_REFINE, True, out)
    return out[2] - dy


def _solve_row(nodes, px, py, ca, sa, w, e_d, e_m, g, h, dx, dy, t_max, n, u_min, u_max,
               ratio, out):
    """(v* [m/s] or inf, flights used, u*/u_free) for one (α, ω); see the module docstring."""
    du, dv = dx - px, dy - py
    slope = g * du * du / (2.0 * ca * ca)          # −∂(q_y − d_y)/∂u of eq. (32)
    rise = du * sa / ca - dv                       # q_y − d_y at u = 0, any drag and spin
    u_free = rise / slope                          # the drag-free root
    if not (du > 0.0 and ca > 0.0 and u_free > 0.0 and math.isfinite(u_free)):
        return math.inf, 0, ratio                  # d behind p, or α at or below sight
    u = min(max(u_free * ratio, u_min), u_max)
    slow_u = fast_u = math.nan                     # bracket: f < 0 (or no crossing), f ≥ 0
    slow_f = fast_f = math.nan
    last_u = last_f = math.nan                     # the previous finite point (secant)
    side = 0                                       # Illinois: the end moved last time
    halvings = 0                                   # of a bracket whose slow end misses d_x
    used = 0
    for flights in range(1, MAX_FLIGHTS + 1):
        used = flights
        f = _dy_at(nodes, px, py, 1.0 / math.sqrt(u), ca, sa, w, e_d, e_m, g, h, dx, dy,
                   t_max, n, out)
        if math.isfinite(f) and abs(f) <= DY_TOL:
            return 1.0 / math.sqrt(u), flights, u / u_free
        if not f >= 0.0:                           # below d, or d_x not reached: too slow
            if side == 1 and math.isfinite(fast_f):
                fast_f *= 0.5                      # Illinois
            slow_u, slow_f, side = u, f, 1
        else:
            if side == 2 and math.isfinite(slow_f):
                slow_f *= 0.5
            fast_u, fast_f, side = u, f, 2
        secant = math.nan                          # through the last two finite points
        if math.isfinite(f) and math.isfinite(last_f) and last_f != f:
            secant = u - f * (u - last_u) / (f - last_f)
        if math.isfinite(f):
            last_u, last_f = u, f
        if not math.isnan(slow_u) and not math.isnan(fast_u):       # bracketed
            if abs(slow_u - fast_u) <= U_TOL * fast_u:
                break
            if min(slow_u, fast_u) < secant < max(slow_u, fast_u):
                u = secant
            elif math.isfinite(slow_f):
                u = fast_u + (slow_u - fast_u) * fast_f / (fast_f - slow_f)
            else:
                halvings += 1
                if halvings > NO_CROSSING_HALVINGS:
                    break
                u = 0.5 * (slow_u + fast_u)
            continue
        if math.isfinite(f):                       # one side only: a secant step
            nxt = secant if secant > 0.0 else u + f * u / (rise - f)   # else the chord from
            if not nxt > 0.0:                                          # u = 0 (straight line)
                nxt = u + f / slope
        else:
            nxt = u / GROWTH                       # no crossing yet: faster
        nxt = min(max(nxt, u / GROWTH, u_min), GROWTH * u, u_max)
        if nxt == u:                               # at the end of the speed range
            return math.inf, flights, ratio
        u = nxt
    if math.isnan(slow_u) or math.isnan(fast_u) or not math.isfinite(slow_f):
        return math.inf, used, ratio               # no root bracketed
    u = fast_u + (slow_u - fast_u) * fast_f / (fast_f - slow_f)
    return 1.0 / math.sqrt(u), used, u / u_free


def _warm_start(r, stride, speed, ratios, last):
    """Row r's starting ratio: row r − stride's (the same spin at the previous angle) when it
    has a root, extrapolated from r − 2 stride when that has one too, else `last`."""
    if r >= stride and math.isfinite(speed[r - stride]):
        if r >= 2 * stride and math.isfinite(speed[r - 2 * stride]):   # extrapolated
            return 2.0 * ratios[r - stride] - ratios[r - 2 * stride]
        return ratios[r - stride]
    return last


def _solve_span(first, step, px, py, ca, sa, w, e_d, e_m, g, dx, dy, t_max, n, u_min,
                u_max, stride, speed, flights, ratios):
    """`_solve_row` for the rows first, first + step, … (ca[r], sa[r], w[r]), each
    warm-started (`_warm_start`) from row r − stride (the same spin at the previous angle)
    when it has a root, else from the last root of the rows this span solved."""
    nodes = np.empty((n + 1, 6))
    out = np.empty(5)
    h = t_max / n
    last = 1.0
    for r in range(first, ca.shape[0], step):
        speed[r], flights[r], ratios[r] = _solve_row(nodes, px, py, ca[r], sa[r], w[r], e_d,
                                                     e_m, g, h, dx, dy, t_max, n, u_min,
                                                     u_max,
                                                     _warm_start(r, stride, speed, ratios, last),
                                                     out)
        if math.isfinite(speed[r]):
            last = ratios[r]


def _solve_rows(px, py, ca, sa, w, e_d, e_m, g, dx, dy, t_max, n, u_min, u_max, stride,
                speed, flights):
    """`_solve_row` for every row in order (one span of step 1: the last root of any row)."""
    _solve_span(0, 1, px, py, ca, sa, w, e_d, e_m, g, dx, dy, t_max, n, u_min, u_max, stride,
                speed, flights, np.empty(ca.shape[0]))


def _solve_chains(px, py, ca, sa, w, e_d, e_m, g, dx, dy, t_max, n, u_min, u_max, stride,
                  speed, flights):
    """`_solve_span` for every chain j < stride (rows j, j + stride, …: one spin at rising
    angles, each from its own chain's last root) on numba's threads (each chain's numbers are
    the same on any number of threads)."""
    ratios = np.empty(ca.shape[0])
    for j in _prange(stride):      # chain j: the rows j, j + stride, … (a spin's angles)
        _solve_span(j, stride, px, py, ca, sa, w, e_d, e_m, g, dx, dy, t_max, n, u_min, u_max,
                    stride, speed, flights, ratios)


def _crossings_dy(px, py, vx, vy, w, e_d, e_m, g, dx, dy, t_max, n, out):
    """q_y − d_y (K,) of K flights from one point, on the predictor's node grid."""
    nodes = np.empty((n + 1, 6))
    hit = np.empty(5)
    h = t_max / n
    for i in range(vx.shape[0]):
        out[i] = _dy_at(nodes, px, py, 1.0, vx[i], vy[i], w[i], e_d, e_m, g, h, dx, dy,
                        t_max, n, hit)


def _predict_one(px, py, vx, vy, w, e_d, e_m, g, t, n, out):
    """p, v at time t of one flight on n RK4 steps of t / n: out = (p_x, p_y, v_x, v_y)."""
    nodes = np.empty((n + 1, 6))
    h = t / n
    rk4_numba._store(nodes, 0, px, py, vx, vy, w, e_d, e_m, g)
    for j in range(n):
        rk4_numba._advance(nodes, j, h, w, e_d, e_m, g)
    k, s = rk4_numba._local(t, h, n)
    out[0], out[2] = rk4_numba._hermite(nodes, k, s, h, 0)
    out[1], out[3] = rk4_numba._hermite(nodes, k, s, h, 1)


def _predict_decaying(px, py, vx, vy, w, rate, e_d, e_m, g, t, n, out):
    """`_predict_one` with spin w e^{−rate·s} at time s: RK4 of the non-autonomous (35), its
    stages' spins at s_j, s_j + h/2 (twice), s_j + h, each node's acceleration at its time."""
    nodes = np.empty((n + 1, 6))
    h = t / n
    half = 0.5 * h
    sixth = h / 6.0
    rk4_numba._store(nodes, 0, px, py, vx, vy, w, e_d, e_m, g)
    for j in range(n):
        w_mid = w * math.exp(-rate * (j * h + half))
        w_end = w * math.exp(-rate * (j + 1) * h)
        ax, ay = nodes[j, 4], nodes[j, 5]
        v2x, v2y = vx + half * ax, vy + half * ay
        k2x, k2y = rk4_numba._accel(v2x, v2y, w_mid, e_d, e_m, g)
        v3x, v3y = vx + half * k2x, vy + half * k2y
        k3x, k3y = rk4_numba._accel(v3x, v3y, w_mid, e_d, e_m, g)
        v4x, v4y = vx + h * k3x, vy + h * k3y
        k4x, k4y = rk4_numba._accel(v4x, v4y, w_end, e_d, e_m, g)
        px = px + sixth * (vx + 2.0 * v2x + 2.0 * v3x + v4x)
        py = py + sixth * (vy + 2.0 * v2y + 2.0 * v3y + v4y)
        vx = vx + sixth * (ax + 2.0 * k2x + 2.0 * k3x + k4x)
        vy = vy + sixth * (ay + 2.0 * k2y + 2.0 * k3y + k4y)
        rk4_numba._store(nodes, j + 1, px, py, vx, vy, w_end, e_d, e_m, g)
    k, s = rk4_numba._local(t, h, n)
    out[0], out[2] = rk4_numba._hermite(nodes, k, s, h, 0)
    out[1], out[3] = rk4_numba._hermite(nodes, k, s, h, 1)


_prange = range if rk4_numba.numba is None else rk4_numba.numba.prange

if rk4_numba.numba is not None:
    _jit = rk4_numba.numba.njit(cache=True, error_model="numpy", nogil=True)
    (_dy_at, _solve_row, _warm_start, _solve_span, _solve_rows, _crossings_dy, _predict_one,
     _predict_decaying) = (_jit(f) for f in (_dy_at, _solve_row, _warm_start, _solve_span,
                                             _solve_rows, _crossings_dy, _predict_one,
                                             _predict_decaying))
    _solve_chains = rk4_numba.numba.njit(cache=True, error_model="numpy", nogil=True,
                                         parallel=True)(_solve_chains)


def predict_one(p: np.ndarray, v: np.ndarray, w: float, e_d: float, e_m: float, t: float,
                g: float = GRAVITY) -> tuple[np.ndarray, np.ndarray]:
    """The RK4 predictor's p(t), v(t) (2,) [m, m/s] of one flight from p, v (2,) with spin w
    [rad/s] at one time t ≥ 0 [s]: the node grid of `rk4_numba.rk4` (n = ⌈t / 0.05 s⌉ steps
    of t / n) and its quintic interpolant, without its input checks (the caller's inputs are
    finite, e_d ≥ 0, t within the horizon)."""
    out = np.empty(4)
    _predict_one(float(p[0]), float(p[1]), float(v[0]), float(v[1]), float(w), float(e_d),
                 float(e_m), float(g), float(t), _steps(float(t)), out)
    return out[:2], out[2:]


def predict_decaying(p: np.ndarray, v: np.ndarray, w: float, rate: float, e_d: float,
                     e_m: float, t: float, g: float = GRAVITY) -> tuple[np.ndarray, np.ndarray]:
    """`predict_one` with the Magnus term's spin decaying as w e^{−rate·s} [rad/s] over the
    flight (rate [1/s] of ω̇_o = −rate·ω_o): p(t), v(t) (2,) on the same node grid."""
    out = np.empty(4)
    _predict_decaying(float(p[0]), float(p[1]), float(v[0]), float(v[1]), float(w),
                      float(rate), float(e_d), float(e_m), float(g), float(t),
                      _steps(float(t)), out)
    return out[:2], out[2:]


def target_speeds(p: np.ndarray, alpha: np.ndarray, w: np.ndarray, e_d: float, e_m: float,
                  d: np.ndarray, t_max: float, g: float = GRAVITY, stride: int = 1,
                  threads: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """v* (R,) [m/s] of the flights from p (2,) [m] at launch angles alpha (R,) [rad] (above
    the line of sight to d, |α| < π/2) with spins w (R,) [rad/s] that pass d (2,) [m] within
    t_max [s] at a speed in `SPEED_RANGE` (inf where none), and the flights each took (R,).
    Row r starts from row r − stride's root (a table's rows: stride = its spins per angle).
    threads > 1: the rows r ≡ j (mod stride) solved as chains of their own (`_solve_span`)
    on up to that many of numba's threads — the same v* to `DY_TOL` in q_y − d_y, not the
    same bits as threads = 1 (a row after one without a root starts from its chain's last
    root), and the same numbers on any number of threads."""
    alpha = np.ascontiguousarray(alpha, dtype=float).ravel()
    w = np.ascontiguousarray(np.broadcast_to(np.asarray(w, dtype=float).ravel(), alpha.shape))
    speed, flights = np.empty(alpha.size), np.empty(alpha.size, dtype=np.int64)
    lo, hi = SPEED_RANGE
    stride = max(1, int(stride))
    args = (float(p[0]), float(p[1]), np.cos(alpha), np.sin(alpha), w, float(e_d),
            float(e_m), float(g), float(d[0]), float(d[1]), float(t_max),
            _steps(float(t_max)), 1.0 / hi**2, 1.0 / lo**2, stride, speed, flights)
    if threads > 1 and rk4_numba.numba is not None:
        numba = rk4_numba.numba
        prior = numba.get_num_threads()
        most = int(getattr(numba.config, "NUMBA_NUM_THREADS", 1))   # the threads launched
        numba.set_num_threads(max(1, min(int(threads), most)))
        try:
            _solve_chains(*args)
        finally:
            numba.set_num_threads(prior)
    else:
        _solve_rows(*args)
    return speed, flights


def crossing_dy(p: np.ndarray, v: np.ndarray, w: np.ndarray, e_d: float, e_m: float,
                d: np.ndarray, t_max: float, g: float = GRAVITY) -> np.ndarray:
    """q_y − d_y (K,) [m] at the first x = d_x of the flights from p (2,) [m] with velocities
    v (K, 2) [m/s] and spins w (K,) [rad/s]; NaN where d_x is not reached within t_max [s].
    The task test of the "rk4" predictor with its grid on the integrator's nodes."""
    v = np.asarray(v, dtype=float)
    w = np.asarray(w, dtype=float)
    out = np.empty(v.shape[0])
    if w.shape != out.shape:
        w = np.broadcast_to(w, out.shape)
    _crossings_dy(float(p[0]), float(p[1]), np.ascontiguousarray(v[:, 0]),
                  np.ascontiguousarray(v[:, 1]), np.ascontiguousarray(w),
                  float(e_d), float(e_m), float(g), float(d[0]), float(d[1]), float(t_max),
                  _steps(float(t_max)), out)
    return out
