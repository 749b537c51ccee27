"""Continuous-discrete propagation of the flight EKF between frames (Appendix D, step 2(a)).

Between the frame times t_{k-1} and t_k the state estimate and its covariance follow

    ẋ = χ(x, ω_o)                       eq. (88)-(89): ṗ = v, v̇ = (0, -g) - e_d‖v‖v + e_m ω v⊥
    Ṗ = N P + P Nᵀ + Q_c                 Appendix D 2(a), N = ∂χ/∂x of eq. (91)

(Q_c = 0 in the paper; `q` adds white acceleration noise of spectral density q on v̇). The state
is either (p, v) (4) or, for online estimation of the drag and lift constants (Section 9.1),
(p, v, e_d, e_m) (6) with ė_d = ė_m = 0; then N has the two extra columns ∂v̇/∂e_d = -‖v‖v and
∂v̇/∂e_m = ω v⊥.

Both are integrated by the predictor's own classical RK4 step of (35)
(`wambat.model.flight.rk4.rk4_step`, the same acceleration and the same default step
`DEFAULT_MAX_STEP` = 0.05 s), the covariance along the step's four velocity stages (N depends
on the velocity only, so this is RK4 of the coupled (x, P) system). N is written with Python
scalars for speed; it equals `wambat.model.flight.acceleration_jacobian` (checked in the
tests). A propagation longer than `MAX_HORIZON` is refused (no flight lasts that long).
Units: m, m/s, s; ω in rad/s.
"""

from __future__ import annotations

import math

import numpy as np

from wambat.errors import InputError
from wambat.model.flight import GRAVITY, acceleration
from wambat.model.flight.rk4 import DEFAULT_MAX_STEP, rk4_step

__all__ = ["DEFAULT_MAX_STEP", "MAX_HORIZON", "flight_derivatives", "propagate"]

MAX_HORIZON = 2.0  # [s] longest propagation: the measured flights last < 1 s before the bounce


def _jacobian(vx: float, vy: float, n: int, omega: float, e_d: float, e_m: float) -> np.ndarray:
    """N = ∂χ/∂x of eq. (91) at velocity (vx, vy) for the state of dimension n = 4 or 6."""
    s = math.hypot(vx, vy)
    lift = e_m * omega
    N = np.zeros((n, n))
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
    return N


def _covariance_rate(N: np.ndarray, P: np.ndarray, q: float) -> np.ndarray:
    NP = N @ P
    dP = NP + NP.T                                           # Ṗ = NP + PNᵀ (+ Q_c)
    if q > 0.0:
        dP[2, 2] += q
        dP[3, 3] += q
    return dP


def flight_derivatives(x: np.ndarray, P: np.ndarray, omega: float, e_d: float, e_m: float,
                       q: float = 0.0, g: float = GRAVITY) -> tuple[np.ndarray, np.ndarray]:
    """(ẋ, Ṗ) of eqs. (88)-(91) at state x (4,) or (6,) and covariance P (n, n).

    For n = 6 the constants are read from x[4], x[5] and `e_d`, `e_m` are ignored.
    """
    n = x.shape[0]
    if n == 6:
        e_d, e_m = float(x[4]), float(x[5])
    dx = np.zeros(n)
    dx[:2] = x[2:4]                                          # ṗ = v, eq. (89)
    dx[2:4] = acceleration(x[2:4], omega, e_d, e_m, g)       # eq. (35)
    N = _jacobian(float(x[2]), float(x[3]), n, omega, e_d, e_m)
    return dx, _covariance_rate(N, P, q)


def propagate(x: np.ndarray, P: np.ndarray, dt: float, omega: float, e_d: float, e_m: float,
              q: float = 0.0, g: float = GRAVITY,
              max_step: float = DEFAULT_MAX_STEP) -> tuple[np.ndarray, np.ndarray]:
    """Integrate (x, P) over 0 ≤ dt ≤ MAX_HORIZON [s] by RK4 in ⌈dt / max_step⌉ equal steps.

    x: (4,) or (6,), P: (n, n); ω_o [rad/s] is held constant over the interval. Returns new
    arrays (the inputs are not modified); P is symmetrised. A dt outside [0, MAX_HORIZON] or
    not finite raises InputError naming it (never hours of integration).
    """
    dt = float(dt)
    if not 0.0 <= dt <= MAX_HORIZON:
        raise InputError(f"propagation interval dt = {dt!r} s must lie in [0, {MAX_HORIZON}]")
    x = x.astype(float, copy=True)
    P = P.astype(float, copy=True)
    if dt == 0.0:
        return x, P
    n = x.shape[0]
    if n == 6:
        e_d, e_m = float(x[4]), float(x[5])
    steps = max(1, math.ceil(dt / max_step - 1e-9))
    h = dt / steps
    p, v = x[:2], x[2:4]
    for _ in range(steps):
        a = acceleration(v, omega, e_d, e_m, g)
        p, v, (v1, v2, v3, v4) = rk4_step(p, v, a, h, omega, e_d, e_m, g)
        N1, N2, N3, N4 = (_jacobian(float(w[0]), float(w[1]), n, omega, e_d, e_m)
                          for w in (v1, v2, v3, v4))
        k1 = _covariance_rate(N1, P, q)
        k2 = _covariance_rate(N2, P + 0.5 * h * k1, q)
        k3 = _covariance_rate(N3, P + 0.5 * h * k2, q)
        k4 = _covariance_rate(N4, P + h * k3, q)
        P = P + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    x[:2], x[2:4] = p, v
    return x, 0.5 * (P + P.T)
