"""The interface between the arm server and an arm: 500 Hz joint references in, state out.

libbarrett runs its real-time loop at 500 Hz and takes a joint position (and velocity)
reference signal (`Wam::trackReferenceSignal`); Barrett's `wam_node` takes `RTJointPos` /
`RTJointVel` streams. An `ArmBackend` is what the server drives at each control tick: it
receives the reference (angle, velocity, acceleration of the paper's joints J1, J2 = WAM
joints 2, 4) and returns the measured state. A real WAM backend maps the paper's angles to
the WAM's with `Arm.wam_from_planar` (joints 1 and 3 held at the locked values) and writes
them to libbarrett's reference (see docs/arm-link.md). The shipped backend is the simulated
WAM in `wambat.sim.link_backend` (the library does not import the simulator).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

__all__ = ["ArmBackend", "MeasuredState"]


@dataclass(frozen=True)
class MeasuredState:
    """The arm after a tick: arm time t [s], angle (2,) [rad], velocity (2,) [rad/s],
    torque (2,) the drives gave [N m] (NaN where unknown)."""

    t: float
    angle: np.ndarray
    velocity: np.ndarray
    torque: np.ndarray


@runtime_checkable
class ArmBackend(Protocol):
    """An arm the server can drive.

    `period`: control period [s] (0.002); `read()`: the current state (used at start, to
    hold the arm where it is); `command(t, angle, velocity, acceleration)`: one tick's
    reference (each (2,), paper's joints, arm time t [s]) → the state after the tick;
    `close()`: leave the arm holding its position (a real backend: libbarrett's `idle` or
    `moveTo(current)`).
    """

    period: float

    def read(self) -> MeasuredState: ...

    def command(self, t: float, angle: np.ndarray, velocity: np.ndarray,
                acceleration: np.ndarray) -> MeasuredState: ...

    def close(self) -> None: ...
