"""The chosen state's exact impact and flight compiled (numba, cache=True): refine and check.

Two steps of a planning cycle act on one state ξ = (φ1, φ2, ω1, ω2) with the exact impact and
the predictor's own flight, and used to pay NumPy call overhead per flight:
- `refine_omega1`: `StateSpace.refine` in one call — ω1 solving the task constraint (53),
  q_y − d_y = 0, near the tabulated root: brackets [ω1 − h, ω1 + h] ∩ [ζ_a, ζ_b] for the
  caller's h (0.01, 0.03, 0.1, 0.3 rad/s) until one brackets a sign change, then Illinois
  false position to |q_y − d_y| ≤ tol (step 2(b)iii; the same iteration as `StateSpace._bisect`);
- `solve_cells`: `StateSpace.extend(pose, omega2)` without tables — step 2 for K cells:
  ω2 reachable, [ζ_a, ζ_b] (55), the l + 1 samples of ω1 with the exact impact and the flight,
  the first bracket of a sign change and the same Illinois iteration;
- `strike_one`: `StateSpace.strike` for one state (the final check of a plan): the exact
  impact and the first crossing of x = d_x on the task test's grid.

Per state: u_b = J ω (52), v⁻ = u_o − u_b (2), Stronge's impulse (`impact_numba.impulse`,
Section 2), v⁺ = v_o + I / m_o (6), ω⁺ = ω_o + (r_o × I) / σ_o (7); the flight by the RK4
predictor's compiled integrator of (35) (`rk4_numba`, via `flight_kernel`). The inputs are the
per-pose arrays of `cells.pack_poses` and W (m, 2, 2); the cycle validated them (the
planner's estimate check at its entry), so nothing is checked here. The NumPy references are
`StateSpace.refine(..., compiled=False)` and `StateSpace.strike`; the tests compare both.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from wambat.model.flight import rk4_numba
from wambat.planning import flight_kernel
from wambat.planning.cells_numba import _frac, _in_union, _zeta
from wambat.planning.impact_numba import impulse
from wambat.prediction.crossing import DEFAULT_X_TOL, MAX_REFINE

__all__ = ["refine_omega1", "solve_cells", "strike_one"]


@njit(cache=True, error_model="numpy")
def _exact_after(P, W, p, vox, voy, omega_o, mass, sigma, mu, e, w1, w2):
    """(v⁺_x, v⁺_y, ω⁺, valid) of the exact impact at pose p, ω = (w1, w2); eqs. (52), (2),
    Section 2's impulse, (6), (7) in `StateSpace.impact`'s order."""
    vx = P[p, 5] - (P[p, 7] * w1 + P[p, 8] * w2)            # u_o − J ω, eqs. (2), (52)
    vy = P[p, 6] - (P[p, 9] * w1 + P[p, 10] * w2)
    ix, iy, valid = impulse(W[p, 0, 0], W[p, 0, 1], W[p, 1, 0], W[p, 1, 1], P[p, 11],
                            P[p, 12], vx, vy, mu, e)
    return (vox + ix / mass, voy + iy / mass,
            omega_o + (P[p, 15] * iy - P[p, 16] * ix) / sigma, valid)     # eqs. (6), (7)


@njit(cache=True, error_model="numpy")
def _dy(P, W, p, obj, mu, e, flight, nodes, hit, w1, w2):
    """q_y − d_y [m] of the state's flight (NaN: no valid impact or no crossing of d_x)."""
    vx, vy, w, valid = _exact_after(P, W, p, obj[0], obj[1], obj[2], obj[3], obj[4], mu, e,
                                    w1, w2)
    if not valid:
        return math.nan
    px, py, e_d, e_m, g, dx, dy, t_max = (flight[0], flight[1], flight[2], flight[3],
                                          flight[4], flight[5], flight[6], flight[7])
    n = nodes.shape[0] - 1
    return flight_kernel._dy_at(nodes, px, py, 1.0, vx, vy, w, e_d, e_m, g, t_max / n, dx,
                                dy, t_max, n, hit)


@njit(cache=True, error_model="numpy")
def _sign(x):
    """np.sign (NaN for NaN)."""
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else (0.0 if x == 0.0 else math.nan))


@njit(cache=True, error_model="numpy")
def _illinois(P, W, p, obj, mu, e, flight, nodes, hit, w2, a, b, fa, fb, tol, max_iter):
    """ω1 in [a, b] with |q_y − d_y| ≤ tol by Illinois false position (NaN if none)."""
    if abs(fa) <= abs(fb):
        x, fx = a, fa
    else:
        x, fx = b, fb
    side = 0
    for _ in range(max_iter):
        if not abs(fx) > tol:
            break
        c = b - fb * (b - a) / (fb - fa)
        if not (math.isfinite(c) and min(a, b) < c < max(a, b)):
            c = 0.5 * (a + b)
        fc = _dy(P, W, p, obj, mu, e, flight, nodes, hit, c, w2)
        if math.isnan(fc):
            return math.nan
        x, fx = c, fc
        if _sign(fc) == _sign(fa):                                   # root in [c, b]
            if side == 1:
                fb *= 0.5                                            # Illinois
            a, fa, side = c, fc, 1
        else:
            if side == -1:
                fa *= 0.5
            b, fb, side = c, fc, -1
    return x if abs(fx) <= tol else math.nan


@njit(cache=True, error_model="numpy")
def _refine(P, W, p, obj, mu, e, flight, n, w1, w2, halves, tol, max_iter):
    nodes = np.empty((n + 1, 6))
    hit = np.empty(5)
    lo, hi = _zeta(P, p, w2)                                  # [ζ_a, ζ_b], step 2(a)
    if not lo <= hi:
        return math.nan
    for half in halves:
        a, b = max(lo, w1 - half), min(hi, w1 + half)
        fa = _dy(P, W, p, obj, mu, e, flight, nodes, hit, a, w2)
        fb = _dy(P, W, p, obj, mu, e, flight, nodes, hit, b, w2)
        if math.isfinite(fa) and math.isfinite(fb) and _sign(fa) != _sign(fb):
            return _illinois(P, W, p, obj, mu, e, flight, nodes, hit, w2, a, b, fa, fb,
                             tol, max_iter)
    return math.nan


@njit(cache=True, error_model="numpy")
def _solve_cells(P, W, obj, mu, e, flight, n_steps, r1lo, r1hi, r2lo, r2hi, pose, omega2, n,
                 tol, max_iter, omega1, reason):
    nodes = np.empty((n_steps + 1, 6))
    hit = np.empty(5)
    for k in range(pose.shape[0]):
        p, w2 = pose[k], omega2[k]
        omega1[k], reason[k] = math.nan, 3
        if not _in_union(r2lo, r2hi, p, w2):
            reason[k] = 1
            continue
        lo, hi = _zeta(P, p, w2)                                  # step 2(a)
        if not lo <= hi:
            reason[k] = 2
            continue
        g_prev, w_prev = math.nan, math.nan
        for j in range(n + 1):                                    # step 2(b)i-ii
            w1 = lo + (hi - lo) * _frac(j, n)
            g = math.nan
            if _in_union(r1lo, r1hi, p, w1):
                g = _dy(P, W, p, obj, mu, e, flight, nodes, hit, w1, w2)
            if j > 0 and not math.isnan(g_prev) and not math.isnan(g) and (
                    _sign(g_prev) != _sign(g) or g_prev == 0.0):
                root = _illinois(P, W, p, obj, mu, e, flight, nodes, hit, w2, w_prev, w1,
                                 g_prev, g, tol, max_iter)           # step 2(b)iii
                if math.isfinite(root):
                    omega1[k], reason[k] = root, 0
                break
            g_prev, w_prev = g, w1


@njit(cache=True, error_model="numpy")
def _strike(P, W, p, obj, mu, e, flight, n, n_grid, x_tol, max_refine, w1, w2, out):
    """out = (valid, v⁺_x, v⁺_y, ω⁺, t, q_x, q_y, v_x, v_y) at the crossing (NaN: none)."""
    vx, vy, w, valid = _exact_after(P, W, p, obj[0], obj[1], obj[2], obj[3], obj[4], mu, e,
                                    w1, w2)
    out[0], out[1], out[2], out[3] = 1.0 if valid else 0.0, vx, vy, w
    for c in range(4, 9):
        out[c] = math.nan
    if not valid:
        return
    t_max = flight[7]
    nodes = np.empty((n + 1, 6))
    rk4_numba._crossing(nodes, flight[0], flight[1], vx, vy, w, flight[2], flight[3],
                        flight[4], t_max / n, flight[5], t_max, n_grid, x_tol, max_refine,
                        False, out[4:9])


def _flight(p: np.ndarray, e_d: float, e_m: float, g: float, d: np.ndarray,
            t_max: float) -> np.ndarray:
    """The flight's constants as the kernels take them: (p_x, p_y, e_d, e_m, g, d_x, d_y,
    t_max)."""
    return np.array([p[0], p[1], e_d, e_m, g, d[0], d[1], t_max], dtype=float)


def refine_omega1(P: np.ndarray, W: np.ndarray, pose: int, obj: np.ndarray, mu: float,
                  e: float, p: np.ndarray, e_d: float, e_m: float, g: float, d: np.ndarray,
                  t_max: float, omega1: float, omega2: float, half_widths: tuple,
                  tol: float, max_iter: int) -> float:
    """ω1 [rad/s] of (53) near `omega1` at (pose, omega2) (NaN if no bracket within the
    half-widths or the iteration leaves the valid impacts; see module).

    P (m, 17) from `cells.pack_poses`, W (m, 2, 2) [1/kg]; obj = (v_o,x, v_o,y, ω_o, m_o, σ_o)
    at t*; μ, e; the flight from p (2,) [m] to d (2,) [m] within t_max [s] with e_d, e_m and
    gravity g [m/s²]; the brackets' half-widths [rad/s], widest last; tol [m] on
    |q_y − d_y|, at most max_iter Illinois steps."""
    n = flight_kernel._steps(float(t_max))
    return float(_refine(P, W, int(pose), obj, float(mu), float(e),
                         _flight(p, e_d, e_m, g, d, t_max), n, float(omega1), float(omega2),
                         np.asarray(half_widths, dtype=float), float(tol), int(max_iter)))


def strike_one(P: np.ndarray, W: np.ndarray, pose: int, obj: np.ndarray, mu: float, e: float,
               p: np.ndarray, e_d: float, e_m: float, g: float, d: np.ndarray, t_max: float,
               n_grid: int, omega1: float, omega2: float) -> np.ndarray:
    """(valid, v⁺_x, v⁺_y, ω⁺, t, q_x, q_y, v_x, v_y) (9,) of one state's exact impact and its
    flight's first crossing of x = d_x on `n_grid` intervals of [0, t_max] (the task test's
    search, its tolerances); NaN from t on where none. Arguments as `refine_omega1`."""
    out = np.empty(9)
    _strike(P, W, int(pose), obj, float(mu), float(e), _flight(p, e_d, e_m, g, d, t_max),
            flight_kernel._steps(float(t_max)), int(n_grid), DEFAULT_X_TOL, MAX_REFINE,
            float(omega1), float(omega2), out)
    return out


def solve_cells(P: np.ndarray, W: np.ndarray, obj: np.ndarray, mu: float, e: float,
                p: np.ndarray, e_d: float, e_m: float, g: float, d: np.ndarray, t_max: float,
                reach1: tuple[np.ndarray, np.ndarray], reach2: tuple[np.ndarray, np.ndarray],
                pose: np.ndarray, omega2: np.ndarray, n: int, tol: float, max_iter: int
                ) -> tuple[np.ndarray, np.ndarray]:
    """(ω1 (K,) [rad/s], NaN where none; reason (K,): 0 found, 1 ω2 unreachable, 2 [ζ_a, ζ_b]
    empty, 3 no bracket or no convergence) of the cells pose (K,), omega2 (K,) [rad/s] with n
    subintervals of [ζ_a, ζ_b]; reach1, reach2 the joints' reachable unions (lo, hi) (m, r).
    Other arguments as `refine_omega1`."""
    K = pose.shape[0]
    omega1, reason = np.empty(K), np.empty(K, np.int64)
    c = np.ascontiguousarray
    _solve_cells(P, W, obj, float(mu), float(e), _flight(p, e_d, e_m, g, d, t_max),
                 flight_kernel._steps(float(t_max)), c(reach1[0], float), c(reach1[1], float),
                 c(reach2[0], float), c(reach2[1], float), c(pose, np.int64), c(omega2, float),
                 int(n), float(tol), int(max_iter), omega1, reason)
    return omega1, reason
