"""The arm: the WAM's URDF in Pinocchio, and the 2-DOF planar batting arm derived from it.

- `urdf`: loading the URDF (full and reduced models) and measuring the planar arm from it;
- `planar`: the closed forms of the planar arm (Sections 4.1, 5.1, 5.2), vectorized;
- `ik`: closed-form inverse kinematics, eqs. (43)-(49);
- `arm`: `Arm`, the planar arm with its measured parameters, and `load_arm`;
- `reference`: the same quantities from Pinocchio's algorithms, the closed forms' reference;
- `protocol`: `ArmDynamics` (what the trajectory layer calls on an arm) and `ArmModel`
  (with the bat's kinematics the planner calls);
- `drives`: the drives' reflected inertia and viscous friction, no URDF carries them, and the
  500 Hz control period.
"""

from wambat.model.arm.arm import BAT_FRAMES, PLANAR_JOINTS, Arm, load_arm
from wambat.model.arm.planar import PlanarModel
from wambat.model.arm.protocol import ArmDynamics, ArmModel, ReferenceDynamics

__all__ = ["BAT_FRAMES", "PLANAR_JOINTS", "Arm", "ArmDynamics", "ArmModel", "PlanarModel",
           "ReferenceDynamics", "load_arm"]
