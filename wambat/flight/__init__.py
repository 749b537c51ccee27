"""Projectile flight of the batted object (Section 3.1, Appendices C, D of Jia, Gardner, Mu 2019).

- `dynamics`: the acceleration of eq. (35), its Jacobian (91) and the reference integration.
"""

from wambat.flight.dynamics import (
    GRAVITY,
    acceleration,
    acceleration_jacobian,
    simulate_reference,
)

__all__ = [
    "GRAVITY",
    "acceleration",
    "acceleration_jacobian",
    "simulate_reference",
]
