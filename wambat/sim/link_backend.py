"""The simulated WAM behind the arm server's `ArmBackend` interface (`wambat.link.backend`).

Each 500 Hz tick hands the reference to the simulator's true arm (`wambat.sim.arm.SimulatedArm`:
Pinocchio ABA with the drives' reflected inertia and viscous friction, PD + inverse-dynamics
feed-forward tracking saturated at the torque limits, RK4 over the period) and returns its
state. It records every tick (reference and measured) in bounded arrays for tests and
benchmarks.
"""

from __future__ import annotations

import numpy as np

from wambat.link.backend import MeasuredState
from wambat.model.arm.drives import CONTROL_PERIOD
from wambat.sim.arm import JointReference, SimulatedArm

__all__ = ["SimulatedWam"]

RECORD_TICKS = 60_000     # ticks kept (2 min at 500 Hz); older ones are dropped


class SimulatedWam:
    """A simulated WAM backend. arm: `wambat.model.arm.Arm`; angle: (2,) start pose [rad]."""

    period = CONTROL_PERIOD

    def __init__(self, arm, angle=(0.0, 1.6), record: int = RECORD_TICKS, **sim_options):
        self.sim = SimulatedArm(arm, angle=angle, control_period=self.period, **sim_options)
        self._record = int(record)
        self._rows: list[np.ndarray] = []
        self.ticks = 0

    def read(self) -> MeasuredState:
        s = self.sim.state
        return MeasuredState(s.t, s.angle.copy(), s.velocity.copy(), s.torque.copy())

    def command(self, t, angle, velocity, acceleration) -> MeasuredState:
        s = self.sim.step(JointReference(angle, velocity, acceleration))
        self.ticks += 1
        self._rows.append(np.concatenate([[t], angle, velocity, acceleration, s.angle,
                                          s.velocity, s.torque]))
        if len(self._rows) > self._record:
            del self._rows[: len(self._rows) - self._record]
        return MeasuredState(t, s.angle.copy(), s.velocity.copy(), s.torque.copy())

    def history(self) -> dict[str, np.ndarray]:
        """The recorded ticks: t (n,), reference angle/velocity/acceleration (n, 2) and the
        measured angle, velocity, torque (n, 2)."""
        rows = np.array(self._rows).reshape(-1, 13)
        names = ("ref_angle", "ref_velocity", "ref_acceleration", "angle", "velocity", "torque")
        out = {"t": rows[:, 0]}
        out.update({n: rows[:, 1 + 2 * i: 3 + 2 * i] for i, n in enumerate(names)})
        return out

    def close(self) -> None:
        """Nothing to release: the simulated arm simply stops being stepped."""
