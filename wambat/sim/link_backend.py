"""The simulated WAM behind the arm server, and the closed loop's arm behind the link.

`SimulatedWam` is the shipped `ArmBackend` (and `SimulatedBackend`, `wambat.link.backend`):
each 500 Hz tick hands the reference to the simulator's true arm (`wambat.sim.arm.SimulatedArm`:
Pinocchio ABA with the drives' reflected inertia and viscous friction, PD + inverse-dynamics
feed-forward tracking saturated at the torque limits, RK4 over the period) and returns its
state. It records every tick (reference and measured) in bounded arrays for tests and
benchmarks. On the simulated clock it is reset to each episode's true arm (its per-throw
masses, inertias and friction) and probed and jolted at the strike.

`LocalArm` and `RemoteArm` are the closed loop's arm when its plans go through the link
(`run_episode(..., arm_link=...)`): each cycle's plan becomes a `SwingSegment` (the quartic
(59) and T_f the duration of the arm's follow-through law,
`wambat.trajectory.follow_through`) that the arm side checks and
installs from its t_a; each 2 ms tick is a TICK request on the episode's clock. `LocalArm`
runs the arm side's `SimulatedClock` in process; `RemoteArm` sends the same requests over
TCP to `wambat arm-server --clock simulated` and keeps a copy of the accepted plan (the
server's reported reference must equal it bit for bit, else `StateError`). The two give the
same episode for a seed (tests/link/test_closed_loop.py). Whole throws and campaigns through
them: `wambat.sim.linked`.
"""

from __future__ import annotations

import numpy as np

from wambat.errors import InputError, StateError
from wambat.link.backend import MeasuredState, Reference, TickState
from wambat.link.client import ArmClient, segment_with_follow_through
from wambat.link.executor import Executor
from wambat.link.protocol import SimOp, SimRequest, SimState, Verdict
from wambat.link.safety import DEFAULT_METHOD, SafetyCheck, SafetyLimits
from wambat.link.simclock import SimulatedClock, truth_arguments
from wambat.model.arm.drives import CONTROL_PERIOD
from wambat.sim.arm import ArmState, ArmTruth, JointReference, SimulatedArm

__all__ = ["LocalArm", "RemoteArm", "SimulatedWam"]

RECORD_TICKS = 60_000     # ticks kept (2 min at 500 Hz); older ones are dropped


def _tick_state(s: ArmState) -> TickState:
    return TickState(s.t, s.angle.copy(), s.velocity.copy(), np.array(s.torque),
                     np.array(s.saturated), np.array(s.tracking_error))


class SimulatedWam:
    """A simulated WAM backend. arm: `wambat.model.arm.Arm`; angle: (2,) start pose [rad]."""

    period = CONTROL_PERIOD

    def __init__(self, arm, angle=(0.0, 1.6), record: int = RECORD_TICKS, **sim_options):
        self.arm = arm
        self._options = sim_options
        self.sim = SimulatedArm(arm, angle=angle, control_period=self.period, **sim_options)
        self._record = int(record)
        self._rows: list[np.ndarray] = []
        self.ticks = 0

    def read(self) -> MeasuredState:
        s = self.sim.state
        return MeasuredState(s.t, s.angle.copy(), s.velocity.copy(), s.torque.copy())

    def _log(self, t, angle, velocity, acceleration, s: ArmState) -> None:
        self.ticks += 1
        self._rows.append(np.concatenate([[t], angle, velocity, acceleration, s.angle,
                                          s.velocity, s.torque]))
        if len(self._rows) > self._record:
            del self._rows[: len(self._rows) - self._record]

    def command(self, t, angle, velocity, acceleration) -> MeasuredState:
        s = self.sim.step(JointReference(angle, velocity, acceleration))
        self._log(t, angle, velocity, acceleration, s)
        return MeasuredState(t, s.angle.copy(), s.velocity.copy(), s.torque.copy())

    # ------------------------------------------------------------------ simulated clock
    def reset(self, angle: np.ndarray, truth: np.ndarray) -> TickState:
        """The episode's true arm (truth (8,): mass, inertia scales, armature, friction of
        J1, J2) at rest at angle (2,) [rad], t = 0."""
        u = [(float(truth[i]), float(truth[i + 1])) for i in range(0, 8, 2)]
        self.sim = SimulatedArm(self.arm, ArmTruth(u[0], u[1], u[2], u[3]), angle=angle,
                                control_period=self.period, **self._options)
        self._rows.clear()
        return _tick_state(self.sim.state)

    def step(self, reference: Reference, ahead: Reference) -> TickState:
        """One period: the reference at the tick, the mid-tick one for the feed-forward."""
        t = self.sim.t
        s = self.sim.step(JointReference(*reference), JointReference(*ahead))
        self._log(t, *reference, s)
        return _tick_state(s)

    def within_tick(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        angle, velocity = self.sim.state_within_tick(t)
        return angle, velocity, self.sim.mass_matrix(angle)

    def jump(self, t: float, d_omega: np.ndarray) -> TickState:
        self.sim.jump_within_tick(t, d_omega)
        return _tick_state(self.sim.state)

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


class _LinkedArm:
    """The closed loop's arm behind the link: `SimulatedArm`'s stepping API (`step`,
    `state_within_tick`, `mass_matrix`, `jump_within_tick`, `angle`, `velocity`,
    `control_period`) plus `submit(trajectory)`, `reference(t)` of the accepted plan and
    `running`, the last trajectory the arm accepted (None before any)."""

    control_period = CONTROL_PERIOD

    def __init__(self, arm, truth: ArmTruth, rest: np.ndarray, method: str):
        self.arm = arm
        self.method = method
        self.limits = SafetyLimits.from_arm(arm)
        self._next = 0.0                           # [s] the next tick's time
        self._probe: tuple[np.ndarray, np.ndarray] | None = None
        self.running = None
        state = self._ask(SimOp.RESET, *truth_arguments(
            rest, truth.mass_scale, truth.inertia_scale, truth.armature,
            truth.viscous_friction))
        self.angle, self.velocity = state.angle.copy(), state.velocity.copy()

    # the transport: one request, one state; one segment, one verdict; the plan's reference
    def _request(self, request: SimRequest) -> SimState:
        raise NotImplementedError

    def _send(self, segment) -> SafetyCheck:
        raise NotImplementedError

    def reference(self, t: float) -> JointReference:
        """The accepted plan's reference at arm time t [s]."""
        raise NotImplementedError

    def _ask(self, op: SimOp, *arguments: float) -> SimState:
        state = self._request(SimRequest(op, arguments))
        if state.verdict is not Verdict.ACCEPTED:
            raise StateError(f"the arm refused {op.name} {arguments[:3]}: {state.verdict.name}")
        return state

    def submit(self, trajectory) -> SafetyCheck:
        """Stream a plan's trajectory (the arm checks it; installed from t_a if it passes)."""
        check = self._send(segment_with_follow_through(trajectory))
        if check.ok:
            self.running = trajectory
        return check

    def step(self, reference: JointReference, ahead: JointReference | None = None) -> ArmState:
        """One tick on the arm's side; `reference` must be what the arm commands (its plan's
        reference at the tick: `reference(t)`), else StateError. `ahead` is the arm's own."""
        t = self._next
        s = self._ask(SimOp.TICK, t)
        self._next = t + self.control_period
        given = (reference.angle, reference.velocity, reference.acceleration)
        if not all(np.array_equal(a, b) for a, b in
                   zip(given, (s.ref_angle, s.ref_velocity, s.ref_acceleration), strict=True)):
            raise StateError(f"the arm's reference at t = {t:.3f} s, {s.ref_angle.tolist()}, "
                             f"differs from its accepted plan's, {reference.angle.tolist()}")
        self.angle, self.velocity = s.angle.copy(), s.velocity.copy()
        self._probe = None
        return ArmState(s.t, s.angle, s.velocity, s.torque, s.saturated, s.tracking_error)

    def state_within_tick(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        s = self._ask(SimOp.PROBE, t)
        self._probe = (s.angle.copy(), s.mass_matrix.copy())
        return s.angle.copy(), s.velocity.copy()

    def mass_matrix(self, phi=None) -> np.ndarray:
        """The true M (2, 2) at the angle last probed (InputError for another angle)."""
        if self._probe is None or (phi is not None and not np.array_equal(phi, self._probe[0])):
            raise InputError(f"mass matrix at phi = {phi!r}: only the angle probed inside the "
                             "last tick is known through the link")
        return self._probe[1].copy()

    def jump_within_tick(self, t: float, d_omega: np.ndarray) -> None:
        d = np.asarray(d_omega, float).reshape(2)
        s = self._ask(SimOp.JUMP, t, float(d[0]), float(d[1]))
        self.angle, self.velocity = s.angle.copy(), s.velocity.copy()


class LocalArm(_LinkedArm):
    """The arm side's `SimulatedClock` in process (the same code the server runs)."""

    def __init__(self, arm, truth: ArmTruth, rest: np.ndarray, method: str = DEFAULT_METHOD):
        self.clock = SimulatedClock(arm, SimulatedWam(arm, angle=rest), method=method)
        super().__init__(arm, truth, rest, method)

    def _request(self, request: SimRequest) -> SimState:
        return self.clock.answer(request)

    def _send(self, segment) -> SafetyCheck:
        return self.clock.submit(segment)

    def reference(self, t: float) -> JointReference:
        return JointReference(*self.clock.executor.reference(t))


class RemoteArm(_LinkedArm):
    """The arm behind `wambat arm-server --clock simulated`, through an `ArmClient`."""

    def __init__(self, client: ArmClient, arm, truth: ArmTruth, rest: np.ndarray,
                 method: str = DEFAULT_METHOD):
        self.client = client
        self.plan = Executor(arm, SafetyLimits.from_arm(arm), np.asarray(rest, float), 0.0,
                             method)                 # a copy of what the arm accepted
        super().__init__(arm, truth, rest, method)

    def _request(self, request: SimRequest) -> SimState:
        return self.client.simulate(request)

    def _send(self, segment) -> SafetyCheck:
        status = self.client.request(segment)
        if status.verdict is Verdict.ACCEPTED:
            self.plan.install_accepted(segment)
        return SafetyCheck(status.verdict)

    def reference(self, t: float) -> JointReference:
        return JointReference(*self.plan.reference(t))
