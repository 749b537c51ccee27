"""Planar flight dynamics of a spinning object under gravity, drag and Magnus (Section 3.1.2).

Implements the acceleration of eq. (35), its Jacobian with respect to the velocity (the
velocity block of eq. (91), Appendix D), and an accurate numerical integration of (35) with
scipy's `solve_ivp` that serves as the reference for every approximation in `wambat.model.flight`.

Conventions: the work plane Π with x horizontal and y up; positions in m, velocities in m/s,
angular velocity ω about the normal of Π in rad/s (counter-clockwise positive), e_d and e_m
in the units of eq. (36) (1/m and 1/rad·... so that e_d ‖v‖ v and e_m ω v⊥ are in m/s²).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import solve_ivp

from wambat.config import GRAVITY  # g = 9.81 m/s², defined once for the project
from wambat.errors import InputError, NumericalError
from wambat.model.flight._inputs import flight_inputs
from wambat.validate import time_axis

__all__ = [
    "GRAVITY",
    "REFERENCE_ATOL",
    "REFERENCE_RTOL",
    "acceleration",
    "acceleration_jacobian",
    "simulate_reference",
]

REFERENCE_RTOL = 1e-10  # relative tolerance of the reference integration
REFERENCE_ATOL = 1e-12  # absolute tolerance of the reference integration [m, m/s]
_PERP = np.array([[0.0, -1.0], [1.0, 0.0]])  # v⊥ = _PERP @ v = (-v_y, v_x), eq. (34)


def acceleration(v: ArrayLike, omega: ArrayLike, e_d: ArrayLike, e_m: ArrayLike,
                 g: float = GRAVITY) -> np.ndarray:
    """Acceleration v̇ of eq. (35): (0, -g) - e_d ‖v‖ v + e_m ω v⊥.

    v: (..., 2) velocity [m/s]; omega, e_d, e_m: scalars or arrays broadcastable to (...).
    Returns (..., 2) [m/s²]. Pure NumPy, no validation (used inside integration loops).
    One state (v of shape (2,), Python-float constants, as in the EKF's propagation) takes a
    path of scalar arithmetic: the same IEEE operations in the same order, so the same bits.
    """
    if (type(v) is np.ndarray and v.shape == (2,) and type(omega) is float
            and type(e_d) is float and type(e_m) is float):
        vx, vy = float(v[0]), float(v[1])
        drag = e_d * float(np.hypot(vx, vy))
        lift = e_m * omega
        return np.array((-drag * vx - lift * vy, -g - drag * vy + lift * vx))  # eq. (35)
    v = np.asarray(v, dtype=float)
    vx, vy = v[..., 0], v[..., 1]
    speed = np.hypot(vx, vy)
    drag = np.multiply(e_d, speed)
    lift = np.multiply(e_m, omega)
    ax = -drag * vx - lift * vy  # eq. (35), v⊥ = (-v_y, v_x)
    ay = -g - drag * vy + lift * vx
    if np.shape(ax) == np.shape(ay):  # the common case, without broadcast_arrays' cost
        out = np.empty(np.shape(ax) + (2,))
        out[..., 0], out[..., 1] = ax, ay
        return out
    return np.stack(np.broadcast_arrays(ax, ay), axis=-1)


def acceleration_jacobian(v: ArrayLike, omega: ArrayLike, e_d: ArrayLike,
                          e_m: ArrayLike) -> np.ndarray:
    """∂v̇/∂v of eq. (35), the lower-right block of N in eq. (91), Appendix D.

    -e_d (‖v‖ U₂ + v vᵀ/‖v‖) + e_m ω [[0, -1], [1, 0]]. At v = 0 the term v vᵀ/‖v‖ is taken
    as its limit 0 (it is bounded by ‖v‖). v: (..., 2); returns (..., 2, 2) [1/s].
    """
    v = np.asarray(v, dtype=float)
    speed = np.linalg.norm(v, axis=-1)[..., None, None]
    outer = v[..., :, None] * v[..., None, :]
    outer_over_speed = np.divide(outer, speed, out=np.zeros_like(outer), where=speed > 0.0)
    e_d = np.asarray(e_d, dtype=float)[..., None, None]
    lift = (np.asarray(e_m, dtype=float) * np.asarray(omega, dtype=float))[..., None, None]
    return -e_d * (speed * np.eye(2) + outer_over_speed) + lift * _PERP


def simulate_reference(p0: ArrayLike, v0: ArrayLike, omega: ArrayLike, e_d: ArrayLike,
                       e_m: ArrayLike, t: ArrayLike, g: float = GRAVITY,
                       rtol: float = REFERENCE_RTOL, atol: float = REFERENCE_ATOL
                       ) -> tuple[np.ndarray, np.ndarray]:
    """Integrate eq. (35) accurately from (p0, v0) at time 0; the reference for all predictors.

    p0, v0: (..., 2) [m, m/s]; omega, e_d, e_m: broadcastable to (...); t: (T,) times ≥ 0 [s]
    (any order). All states are integrated together as one system by DOP853 with tolerances
    rtol / atol and evaluated by the integrator's dense output at t.
    Returns p (..., T, 2) [m] and v (..., T, 2) [m/s]; t = 0 gives the initial state exactly.
    """
    fi = flight_inputs(p0, v0, omega, e_d, e_m)
    t = time_axis("t", t)
    if t.ndim != 1:
        raise InputError(f"t has shape {t.shape}, expected a 1-D array of times")
    batch = fi.batch
    p0, v0 = fi.p0.reshape(-1, 2), fi.v0.reshape(-1, 2)
    omega_f, e_d_f, e_m_f = (x.reshape(-1) for x in (fi.omega, fi.e_d, fi.e_m))
    n = p0.shape[0]
    n_t = t.shape[0]
    p_out = np.empty((n, n_t, 2))
    v_out = np.empty((n, n_t, 2))
    if n == 0 or n_t == 0:
        return p_out.reshape(batch + (n_t, 2)), v_out.reshape(batch + (n_t, 2))

    def rhs(_: float, y: np.ndarray) -> np.ndarray:
        state = y.reshape(n, 4)
        a = acceleration(state[:, 2:], omega_f, e_d_f, e_m_f, g)
        return np.concatenate([state[:, 2:], a], axis=1).reshape(-1)

    y0 = np.concatenate([p0, v0], axis=1).reshape(-1)
    t_end = float(t.max())
    if t_end > 0.0:
        sol = solve_ivp(rhs, (0.0, t_end), y0, method="DOP853", rtol=rtol, atol=atol,
                        dense_output=True)
        if not sol.success:  # pragma: no cover - (35) is smooth; kept as an internal guard
            raise NumericalError(f"reference integration failed: {sol.message}")
        y = sol.sol(t).T.reshape(n_t, n, 4)  # (T, n, 4)
        y = np.where((t == 0.0)[:, None, None], y0.reshape(1, n, 4), y)  # exact at t = 0
    else:
        y = np.broadcast_to(y0.reshape(1, n, 4), (n_t, n, 4))
    p_out[:] = np.swapaxes(y[..., :2], 0, 1)
    v_out[:] = np.swapaxes(y[..., 2:], 0, 1)
    return p_out.reshape(batch + (n_t, 2)), v_out.reshape(batch + (n_t, 2))
