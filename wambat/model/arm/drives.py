"""The WAM's drives: what no URDF carries (`../shared/wam-facts.md`, Barrett's inertial data).

Reflected to the paper's joints J1, J2 (the WAM's joints 2 and 4): the rotors' inertia
I_rotor · Σ_i (∂m_i/∂q_j)² (J2 drives both differential motors: 1.1831e-4 · (28.25² + 16.82²);
J4: 1.0686e-4 · 18²), about +18 % / +26 % on the diagonal of the planar M at the paper's pose,
and the motors' viscous friction 7.21e-4 N·m·s/rad at the rotor reflected the same way. The
controller runs at libbarrett's 500 Hz.
"""

from __future__ import annotations

__all__ = ["CONTROL_PERIOD", "DRIVE_ARMATURE", "DRIVE_VISCOUS_FRICTION"]

DRIVE_ARMATURE = (0.128, 0.0346)        # [kg m²] reflected rotor inertia of J1, J2
DRIVE_VISCOUS_FRICTION = (0.78, 0.23)   # [N m s/rad] reflected viscous friction of J1, J2
CONTROL_PERIOD = 0.002                  # [s] libbarrett's real-time loop (500 Hz)
