"""Continuous-discrete propagation of the flight EKF between frames (Appendix D, step 2(a)).

Between the frame times t_{k-1} and t_k the state estimate and its covariance follow

    ẋ = χ(x, ω_o)                       eq. (88)-(89): ṗ = v, v̇ = (0, -g) - e_d‖v‖v + e_m ω v⊥
    Ṗ = N P + P Nᵀ + Q_c                 Appendix D 2(a), N = ∂χ/∂x of eq. (91)

(Q_c = 0 in the paper; `q` adds white acceleration noise of spectral density q on v̇). Both
are integrated together by classical fourth-order Runge-Kutta with a fixed step no longer
than `max_step`. The state is either (p, v) (4) or, for online estimation of the drag and
lift constants (Section 9.1), (p, v, e_d, e_m) (6) with ė_d = ė_m = 0; then N has the two
extra columns ∂v̇/∂e_d = -‖v‖v and ∂v̇/∂e_m = ω v⊥.

The right-hand side is written with Python scalars for speed (a few µs per evaluation); it
equals `wambat.model.flight.acceleration` / `acceleration_jacobian` (checked in the tests).
Units: m, m/s, s; ω in rad/s.
"""

from __future__ import annotations

import math

import numpy as np

from wambat.model.flight import GRAVITY

__all__ = ["DEFAULT_MAX_STEP", "flight_derivatives", "propagate"]

DEFAULT_MAX_STEP = 1.0e-2  # longest RK4 step [s]: one step per 142-fps frame (error ~1e-11 m, docs)


def flight_derivatives(x: np.ndarray, P: np.ndarray, omega: float, e_d: float, e_m: float,
                       q: float = 0.0, g: float = GRAVITY) -> tuple[np.ndarray, np.ndarray]:
    """(ẋ, Ṗ) of eqs. (88)-(91) at state x (4,) or (6,) and covariance P (n, n).

    For n = 6 the constants are read from x[4], x[5] and `e_d`, `e_m` are ignored.
    """
    n = x.shape[0]
    vx, vy = float(x[2]), float(x[3])
    if n == 6:
        e_d, e_m = float(x[4]), float(x[5])
    s = math.hypot(vx, vy)
    lift = e_m * omega
    dx = np.zeros(n)
    dx[0], dx[1] = vx, vy                                    # ṗ = v, eq. (89)
    dx[2] = -e_d * s * vx - lift * vy                        # eq. (35), v⊥ = (-v_y, v_x)
    dx[3] = -g - e_d * s * vy + lift * vx
    N = np.zeros((n, n))                                     # eq. (91)
    N[0, 2] = N[1, 3] = 1.0
    if s > 0.0:
        N[2, 2] = -e_d * (s + vx * vx / s)                   # -e_d(‖v‖U₂ + v vᵀ/‖v‖)
        N[2, 3] = -e_d * vx * vy / s - lift                  # + e_m ω [[0, -1], [1, 0]]
        N[3, 2] = -e_d * vx * vy / s + lift
        N[3, 3] = -e_d * (s + vy * vy / s)
    else:
        N[2, 3], N[3, 2] = -lift, lift
    if n == 6:
        N[2, 4], N[3, 4] = -s * vx, -s * vy                  # ∂v̇/∂e_d = -‖v‖v
        N[2, 5], N[3, 5] = -omega * vy, omega * vx           # ∂v̇/∂e_m = ω v⊥
    NP = N @ P
    dP = NP + NP.T                                           # Ṗ = NP + PNᵀ
    if q > 0.0:
        dP[2, 2] += q
        dP[3, 3] += q
    return dx, dP


def propagate(x: np.ndarray, P: np.ndarray, dt: float, omega: float, e_d: float, e_m: float,
              q: float = 0.0, g: float = GRAVITY,
              max_step: float = DEFAULT_MAX_STEP) -> tuple[np.ndarray, np.ndarray]:
    """Integrate (x, P) over dt ≥ 0 [s] by RK4 in ⌈dt / max_step⌉ equal steps.

    x: (4,) or (6,), P: (n, n); ω_o [rad/s] is held constant over the interval. Returns new
    arrays (the inputs are not modified); P is symmetrised.
    """
    if dt <= 0.0:
        return x.copy(), P.copy()
    steps = max(1, math.ceil(dt / max_step - 1e-9))
    h = dt / steps
    x = x.astype(float, copy=True)
    P = P.astype(float, copy=True)
    for _ in range(steps):
        k1x, k1P = flight_derivatives(x, P, omega, e_d, e_m, q, g)
        k2x, k2P = flight_derivatives(x + 0.5 * h * k1x, P + 0.5 * h * k1P, omega, e_d, e_m, q, g)
        k3x, k3P = flight_derivatives(x + 0.5 * h * k2x, P + 0.5 * h * k2P, omega, e_d, e_m, q, g)
        k4x, k4P = flight_derivatives(x + h * k3x, P + h * k3P, omega, e_d, e_m, q, g)
        x = x + (h / 6.0) * (k1x + 2.0 * k2x + 2.0 * k3x + k4x)
        P = P + (h / 6.0) * (k1P + 2.0 * k2P + 2.0 * k3P + k4P)
    return x, 0.5 * (P + P.T)
