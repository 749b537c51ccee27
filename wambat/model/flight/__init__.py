"""Projectile flight of the batted object (Section 3.1, Appendices C, D of Jia, Gardner, Mu 2019).

- `dynamics`: the acceleration of eq. (35), its Jacobian (91) and the reference integration
  `simulate_reference` (scipy solve_ivp, DOP853, rtol 1e-10, atol 1e-12).
- `closed_form`: gravity only (32) and the paper's closed-form approximation (80), (85).
- `rk4`: the accurate cheap predictor, fixed-step RK4 of (35) with dense output.

The predictors over these models and the task test are in `wambat.prediction`.
"""

from wambat.model.flight.closed_form import closed_form, gravity_only
from wambat.model.flight.dynamics import (
    GRAVITY,
    acceleration,
    acceleration_jacobian,
    simulate_reference,
)
from wambat.model.flight.rk4 import DenseTrajectory, rk4, rk4_trajectory

__all__ = [
    "GRAVITY",
    "DenseTrajectory",
    "acceleration",
    "acceleration_jacobian",
    "closed_form",
    "gravity_only",
    "rk4",
    "rk4_trajectory",
    "simulate_reference",
]
