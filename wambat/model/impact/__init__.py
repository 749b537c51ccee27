"""Planar frictional impact of the bat and the object (Sections 2 and 5.2 of the paper).

- `solve(W, n, v, mu, e, hypothesis="stronge")`: one impact in closed form, with
  event sequence, final contact mode, I_nc, I_ns, I_nr, impulse and energy balance;
- `solve_batch(...)`: the same over batch axes (the planner's hot path), with a
  validity mask instead of exceptions;
- `inverse_inertia(...)`: W for two free bodies (5), an immovable bat (57) or a bat
  on an arm of finite inertia (W_o + J M^-1 J^T, from eq. 56), and
  `joint_velocity_jump` for the arm's Delta theta_dot of eq. (56);
- `object_after`, `bat_after`, `contact_velocity`: eqs. (1), (2), (6), (7);
- `object_after_impact`: the batted object's v_o^+, omega_o^+ in one batched call;
- `integrate_batch`: an independent numerical integration of the impact in I_n,
  the reference the closed form is tested against.
"""

from wambat.model.impact.batting import BattedObject, object_after_impact
from wambat.model.impact.closed_form import (
    FINAL_MODES,
    HYPOTHESES,
    SEQUENCES,
    ImpactBatch,
    ImpactResult,
    solve,
    solve_batch,
)
from wambat.model.impact.inertia import (
    INVERSE_INERTIA,
    inverse_inertia,
    inverse_inertia_arm,
    inverse_inertia_free,
    inverse_inertia_object,
    joint_velocity_jump,
    perp,
)
from wambat.model.impact.velocities import (
    bat_after,
    contact_velocity,
    cross,
    kinetic_energy,
    object_after,
    point_velocity,
)

__all__ = [
    "BattedObject",
    "FINAL_MODES",
    "HYPOTHESES",
    "INVERSE_INERTIA",
    "SEQUENCES",
    "ImpactBatch",
    "ImpactResult",
    "bat_after",
    "contact_velocity",
    "cross",
    "inverse_inertia",
    "inverse_inertia_arm",
    "inverse_inertia_free",
    "inverse_inertia_object",
    "joint_velocity_jump",
    "kinetic_energy",
    "object_after",
    "object_after_impact",
    "perp",
    "point_velocity",
    "solve",
    "solve_batch",
]
