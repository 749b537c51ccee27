"""The crossing's first-order sensitivities of K batting states, compiled (numba, cache=True).

For each state k = (pose, ω1, ω2) of one t* the kernel solves the exact impact and the
post-impact flight to the first crossing of x = d_x (the same steps as
`strike_numba.strike_one`: u_b = J ω (52), v⁻ = u_o − u_b (2), Stronge's impulse (Section 2),
v⁺ = v_o + I / m_o (6), ω⁺ = ω_o + (r_o × I) / σ_o (7), the RK4 predictor of (35) and its
first-crossing search), once at the planner's values and once per uncertain quantity with that
one quantity moved by its step (forward differences):

    θ = (e, μ, e_d, e_m, v_o,x, v_o,y, ω_o)      (the object's v_o, ω_o at t*)

The object's velocity and spin enter the impact through its contact point's velocity
u_o = v_o + ω_o r_o⊥ (eq. 2) and the momentum balance (6), (7); a step δv, δω moves both. The
result per state is q_y at the crossing, the velocity there (the slope a horizontal window
reads) and g_j = ∂q_y/∂θ_j (K, 7) [m per unit of θ_j]; NaN everywhere for a state whose
nominal impact or crossing fails, NaN in g_j when the moved one fails (a state at the edge of
validity). The reference is the NumPy impact `wambat.model.impact.solve` and the predictor's
`task_test` (`tests/planning/test_robust.py` compares the gradients with their central
differences).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from wambat.model.flight import rk4_numba
from wambat.planning import flight_kernel
from wambat.planning.impact_numba import impulse
from wambat.prediction.crossing import DEFAULT_X_TOL, MAX_REFINE

__all__ = ["PARAMETERS", "sensitivities"]

PARAMETERS = ("e", "mu", "e_d", "e_m", "v_x", "v_y", "omega")
RELATIVE_STEP = 1e-5     # steps of e, μ, e_d, e_m: this × the value (at least STEP_FLOOR)
STEP_FLOOR = 1e-6
VELOCITY_STEP = 1e-5     # [m/s]
SPIN_STEP = 1e-4         # [rad/s]


@njit(cache=True, error_model="numpy")
def _cross(P, W, p, obj, mu, e, e_d, e_m, flight, dvx, dvy, dw, w1, w2, nodes, n_grid,
           x_tol, max_refine, out):
    """out = (t, q_x, q_y, v_x, v_y) of the state's flight with the object's v_o, ω_o moved by
    (dvx, dvy, dw) (NaN: no valid impact or no crossing)."""
    for c in range(5):
        out[c] = math.nan
    ux = P[p, 5] + dvx - dw * P[p, 16] - (P[p, 7] * w1 + P[p, 8] * w2)   # eqs. (2), (52)
    uy = P[p, 6] + dvy + dw * P[p, 15] - (P[p, 9] * w1 + P[p, 10] * w2)
    ix, iy, valid = impulse(W[p, 0, 0], W[p, 0, 1], W[p, 1, 0], W[p, 1, 1], P[p, 11],
                            P[p, 12], ux, uy, mu, e)
    if not valid:
        return
    mass, sigma = obj[3], obj[4]
    vx = obj[0] + dvx + ix / mass                                        # eq. (6)
    vy = obj[1] + dvy + iy / mass
    w = obj[2] + dw + (P[p, 15] * iy - P[p, 16] * ix) / sigma             # eq. (7)
    t_max = flight[7]
    n = nodes.shape[0] - 1
    rk4_numba._crossing(nodes, flight[0], flight[1], vx, vy, w, e_d, e_m, flight[4],
                        t_max / n, flight[5], t_max, n_grid, x_tol, max_refine, False, out)


@njit(cache=True, error_model="numpy")
def _sensitivities(P, W, pose, omega1, omega2, obj, mu, e, flight, n, n_grid, x_tol,
                   max_refine, steps, q_y, v_end, grad):
    nodes = np.empty((n + 1, 6))
    base = np.empty(5)
    moved = np.empty(5)
    e_d, e_m = flight[2], flight[3]
    for k in range(pose.shape[0]):
        p, w1, w2 = pose[k], omega1[k], omega2[k]
        _cross(P, W, p, obj, mu, e, e_d, e_m, flight, 0.0, 0.0, 0.0, w1, w2, nodes, n_grid,
               x_tol, max_refine, base)
        q_y[k], v_end[k, 0], v_end[k, 1] = base[2], base[3], base[4]
        for j in range(7):
            grad[k, j] = math.nan
        if not math.isfinite(base[2]):
            continue
        for j in range(7):
            h = steps[j]
            _cross(P, W, p, obj, mu + (h if j == 1 else 0.0), e + (h if j == 0 else 0.0),
                   e_d + (h if j == 2 else 0.0), e_m + (h if j == 3 else 0.0), flight,
                   h if j == 4 else 0.0, h if j == 5 else 0.0, h if j == 6 else 0.0, w1, w2,
                   nodes, n_grid, x_tol, max_refine, moved)
            grad[k, j] = (moved[2] - base[2]) / h


def steps_of(mu: float, e: float, e_d: float, e_m: float) -> np.ndarray:
    """The forward-difference steps (7,) of θ (module docstring)."""
    rel = [max(RELATIVE_STEP * abs(x), STEP_FLOOR) for x in (e, mu, e_d, e_m)]
    return np.array(rel + [VELOCITY_STEP, VELOCITY_STEP, SPIN_STEP], dtype=float)


def sensitivities(P: np.ndarray, W: np.ndarray, pose: np.ndarray, omega1: np.ndarray,
                  omega2: np.ndarray, obj: np.ndarray, mu: float, e: float, p: np.ndarray,
                  e_d: float, e_m: float, g: float, d: np.ndarray, t_max: float, n_grid: int
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q_y (K,) [m], the velocity at the crossing (K, 2) [m/s], ∂q_y/∂θ (K, 7)) of the
    states pose (K,), ω1, ω2 (K,) [rad/s]; θ as `PARAMETERS`. P (m, 17) from
    `cells.pack_poses`, W (m, 2, 2) [1/kg], obj = (v_o,x, v_o,y, ω_o, m_o, σ_o) at t*, μ, e;
    the flight from p (2,) [m] to the line x = d_x within t_max [s] with e_d, e_m, gravity g,
    its first crossing on `n_grid` intervals (the arguments of `strike_numba.strike_one`)."""
    c = np.ascontiguousarray
    K = int(np.size(pose))
    q_y, v_end, grad = np.empty(K), np.empty((K, 2)), np.empty((K, 7))
    flight = np.array([p[0], p[1], e_d, e_m, g, d[0], d[1], t_max], dtype=float)
    _sensitivities(c(P, float), c(W, float), c(pose, np.int64), c(omega1, float),
                   c(omega2, float), c(obj, float), float(mu), float(e), flight,
                   flight_kernel._steps(float(t_max)), int(n_grid), DEFAULT_X_TOL, MAX_REFINE,
                   steps_of(mu, e, e_d, e_m), q_y, v_end, grad)
    return q_y, v_end, grad
