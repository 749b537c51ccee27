"""The interface between the arm server and an arm: 500 Hz joint references in, state out.

libbarrett runs its real-time loop at 500 Hz and takes a joint position (and velocity)
reference signal (`Wam::trackReferenceSignal`); Barrett's `wam_node` takes `RTJointPos` /
`RTJointVel` streams. An `ArmBackend` is what the server drives at each control tick: it
receives the reference (angle, velocity, acceleration of the paper's joints J1, J2 = WAM
joints 2, 4) and returns the measured state. A real WAM backend maps the paper's angles to
the WAM's with `Arm.wam_from_planar` (joints 1 and 3 held at the locked values) and writes
them to libbarrett's reference (see docs/arm-link.md). The shipped backend is the simulated
WAM in `wambat.sim.link_backend` (the library does not import the simulator).

`SimulatedBackend` is what a server on the simulated clock (`wambat.link.simclock`) needs in
addition: a reset to an episode's true arm, a tick with the mid-tick reference for the
feed-forward, and the strike's probe and velocity jump inside the last tick.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

__all__ = ["ArmBackend", "MeasuredState", "SimulatedBackend", "TickState"]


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


@dataclass(frozen=True)
class TickState:
    """A simulated arm after a control tick: time t [s], angle, velocity (2,) [rad, rad/s],
    torque (2,) held over the tick [N m], saturated (2,) bool (the torque hit a limit),
    tracking_error (2,) φ_r − φ at the tick's start [rad]."""

    t: float
    angle: np.ndarray
    velocity: np.ndarray
    torque: np.ndarray
    saturated: np.ndarray
    tracking_error: np.ndarray


Reference = tuple[np.ndarray, np.ndarray, np.ndarray]   # angle, velocity, acceleration (2,)


@runtime_checkable
class SimulatedBackend(ArmBackend, Protocol):
    """A simulated arm the server can step on the episode's clock.

    `reset(angle, truth)`: at rest at angle (2,) [rad] at t = 0, with truth (8,) = mass
    scale, inertia scale, armature [kg m²], viscous friction [N m s/rad] of J1, J2;
    `step(reference, ahead)`: one period with the reference at the tick and at mid-tick;
    `within_tick(t)`: (angle, velocity, mass matrix (2, 2)) at t inside the last tick;
    `jump(t, d_omega)`: the last tick redone with ω jumping by d_omega (2,) at t.
    """

    def reset(self, angle: np.ndarray, truth: np.ndarray) -> TickState: ...

    def step(self, reference: Reference, ahead: Reference) -> TickState: ...

    def within_tick(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...

    def jump(self, t: float, d_omega: np.ndarray) -> TickState: ...
