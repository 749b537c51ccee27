"""The batted object's motion in one call: eq. (2), W, the impact, eqs. (6), (7).

`object_after_impact` is what the planner evaluates for many candidate bat states:
given the object's pre-impact motion, the contact geometry and the bat's contact
velocity u_b, it returns the object's post-impact velocity and angular velocity.
By default W is eq. (57) (the paper's arm of infinite inertia); pass `J` and `M`
for the arm-inclusive W = W_o + J M^-1 J^T. Vectorized; bad rows are NaN and flagged.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from wambat.model.impact.closed_form import ImpactBatch, solve_batch
from wambat.model.impact.inertia import inverse_inertia_arm, inverse_inertia_object
from wambat.model.impact.velocities import object_after, point_velocity

__all__ = ["BattedObject", "object_after_impact"]


@dataclass(frozen=True)
class BattedObject:
    """Post-impact object motion over a batch shape S."""

    v: np.ndarray  # S+(2,) object velocity v_o^+ [m/s], eq. (6)
    omega: np.ndarray  # S angular velocity omega_o^+ [rad/s], eq. (7)
    valid: np.ndarray  # S bool: the row was a valid impact
    impact: ImpactBatch  # the solved impacts (impulse, sequence, energies, ...)


def object_after_impact(v_o: ArrayLike, omega_o: ArrayLike, m_o: ArrayLike,
                        sigma_o: ArrayLike, r_o: ArrayLike, n: ArrayLike, u_b: ArrayLike,
                        mu: ArrayLike, e: ArrayLike, *, J: ArrayLike | None = None,
                        M: ArrayLike | None = None,
                        hypothesis: str = "stronge") -> BattedObject:
    """Object velocity and angular velocity after being struck.

    v_o (..., 2) [m/s], omega_o (...) [rad/s]: pre-impact object motion; m_o [kg],
    sigma_o [kg m^2]; r_o (..., 2) contact point minus the object's centre [m];
    n (..., 2) unit normal into the object; u_b (..., 2) velocity of the bat's contact
    point [m/s]; mu, e (...); J (..., 2, k), M (..., k, k) for a finite-inertia arm.
    """
    if (J is None) != (M is None):
        from wambat.errors import InputError

        raise InputError("J and M must be given together (arm-inclusive W) or not at all")
    W = (inverse_inertia_object(m_o, sigma_o, r_o) if J is None or M is None
         else inverse_inertia_arm(m_o, sigma_o, r_o, J, M))
    v = point_velocity(v_o, omega_o, r_o) - np.asarray(u_b, dtype=float)  # eq. (2)
    impact = solve_batch(W, n, v, mu, e, hypothesis)
    v_plus, omega_plus = object_after(v_o, omega_o, m_o, sigma_o, r_o, impact.impulse)
    return BattedObject(v=v_plus, omega=omega_plus, valid=impact.valid, impact=impact)
