"""The arm side of the link on a simulated clock: an episode drives the arm tick by tick.

A closed-loop episode (`wambat.sim.closed_loop`) runs in simulated time: camera frames, plans,
the arm's 500 Hz ticks and the strike follow the episode's clock, not the wall clock. To
stream its plans to an arm server and get the same outcome as in process, the server's
clock must be the episode's: `SimulatedClock` is the arm side's logic in that mode, with no
sockets, used both by `ArmServer(..., clock="simulated")` (each authenticated `SimRequest`
one call here) and in process (`wambat.sim.link_backend.LocalArm`), so the two run the same
code on the same numbers.

- `reset(angle, truth)`: the episode's true arm (`SimulatedBackend.reset`), at rest at
  `angle`, the clock at 0 and the plan a hold there;
- `submit(segment)`: the arm-side checks of `wambat.link.safety` (every one, as on the wall
  clock) against the reference at t_a, the next tick being "now"; installed from t_a if it
  passes;
- `tick(t)`: t must be the next tick (k periods from the reset); the executor's reference at
  t and at t + period/2 (the feed-forward's mid-tick reference) go to the backend, which
  steps one period;
- `probe(t)` and `jump(t, Δω)`: the strike inside the last tick (state and mass matrix at
  the contact time, then the velocity jump of eq. (56)).

Requests that do not fit (a tick off the clock, a probe outside the last tick, a non-finite
or out-of-range argument, one the simulated arm itself refuses) return `Verdict.BAD_REQUEST`
and change nothing. The real-WAM path
stays on the wall clock at 500 Hz (`ArmServer`'s control thread).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wambat.errors import InputError
from wambat.link.backend import Reference, SimulatedBackend, TickState
from wambat.link.executor import Executor, StopOutcome
from wambat.link.protocol import SimOp, SimRequest, SimState, Verdict
from wambat.link.safety import DEFAULT_METHOD, SafetyCheck, SafetyLimits
from wambat.link.segment import SwingSegment

__all__ = ["CLOCK_TOLERANCE", "SimulatedClock", "truth_arguments"]

CLOCK_TOLERANCE = 1e-9      # [s] a tick's time may differ this much from the arm's next tick
MAX_JUMP = 100.0            # [rad/s] largest velocity jump a strike request may ask for
_NO_MASS = np.full((2, 2), math.nan)


def truth_arguments(angle, mass_scale, inertia_scale, armature, viscous_friction) -> tuple:
    """The 10 arguments of a RESET request (angle, then the true arm's four pairs)."""
    return tuple(float(v) for pair in (angle, mass_scale, inertia_scale, armature,
                                       viscous_friction) for v in np.asarray(pair).reshape(2))


@dataclass(frozen=True)
class _Tick:
    state: TickState
    reference: Reference


class SimulatedClock:
    """The arm's plan and simulated arm stepped on the episode's clock (not thread-safe).

    arm: `wambat.model.arm.Arm`; backend: a `SimulatedBackend`; limits: `SafetyLimits`
    (default `SafetyLimits.from_arm(arm)`); method: the check (`safety.METHODS`).
    """

    def __init__(self, arm, backend: SimulatedBackend, limits: SafetyLimits | None = None,
                 method: str = DEFAULT_METHOD):
        self.arm = arm
        self.backend = backend
        self.limits = limits if limits is not None else SafetyLimits.from_arm(arm)
        self.method = method
        self.period = float(backend.period)
        state = backend.read()
        self._start(state.angle, TickState(state.t, state.angle, state.velocity, state.torque,
                                           np.zeros(2, bool), np.zeros(2)))

    def _start(self, angle: np.ndarray, state: TickState) -> None:
        self.executor = Executor(self.arm, self.limits, angle, 0.0, self.method)
        self.next_tick = 0.0
        self.ticked = False                     # a tick ran since the reset (probe, jump)
        zero = np.zeros(2)
        self._last = _Tick(state, (np.array(angle, float), zero, zero))

    # ------------------------------------------------------------------ reading
    @property
    def reference(self) -> Reference:
        """The last tick's reference (angle, velocity, acceleration), each (2,)."""
        return self._last.reference

    def state(self, verdict: Verdict = Verdict.ACCEPTED, segment: int = 0,
              mass_matrix: np.ndarray = _NO_MASS) -> SimState:
        """The arm after the last request, as the wire carries it."""
        s, (a, v, acc) = self._last.state, self._last.reference
        return SimState(verdict, segment, s.t, s.angle, s.velocity, s.torque, s.saturated,
                        s.tracking_error, a, v, acc, mass_matrix)

    # ------------------------------------------------------------------ requests
    def reset(self, angle, truth) -> Verdict:
        """Place the episode's true arm (truth (8,)) at rest at angle (2,) [rad], t = 0."""
        a, u = np.asarray(angle, float).reshape(2), np.asarray(truth, float).reshape(8)
        inside = all(lo <= x <= hi for x, (lo, hi) in
                     zip(a, (j.angle for j in self.limits.joints), strict=True))
        if not (np.all(np.isfinite(u)) and np.all(np.isfinite(a)) and inside
                and np.all(u[:4] > 0.0) and np.all(u[4:] >= 0.0)):
            return Verdict.BAD_REQUEST
        try:
            state = self.backend.reset(a, u)
        except (InputError, ValueError, FloatingPointError):
            return Verdict.BAD_REQUEST
        self._start(a, state)
        return Verdict.ACCEPTED

    def submit(self, segment: SwingSegment) -> SafetyCheck:
        """The arm side's checks of `segment` (the next tick is now); installed if it passes."""
        return self.executor.submit(segment, self.next_tick)

    def tick(self, t: float) -> Verdict:
        """One control period at arm time t [s] (the next tick)."""
        if not abs(t - self.next_tick) <= CLOCK_TOLERANCE:
            return Verdict.BAD_REQUEST
        ex = self.executor
        reference = ex.reference(t)
        ahead = ex.reference(t + 0.5 * self.period)
        ex.prune(t)
        state = self.backend.step(reference, ahead)
        self._last = _Tick(state, reference)
        self.next_tick = t + self.period
        self.ticked = True
        return Verdict.ACCEPTED

    def _in_last_tick(self, t: float) -> bool:
        end = self._last.state.t
        return self.ticked and end - self.period - CLOCK_TOLERANCE <= t <= end + CLOCK_TOLERANCE

    def probe(self, t: float) -> tuple[Verdict, np.ndarray]:
        """(verdict, mass matrix (2, 2)) at t inside the last tick; `probed` reports the angle
        and velocity there."""
        if not self._in_last_tick(t):
            return Verdict.BAD_REQUEST, _NO_MASS
        try:
            angle, velocity, mass = self.backend.within_tick(t)
        except (InputError, ValueError, FloatingPointError):
            return Verdict.BAD_REQUEST, _NO_MASS
        s = self._last.state
        self._probed = TickState(t, angle, velocity, s.torque, s.saturated, s.tracking_error)
        return Verdict.ACCEPTED, mass

    def probed(self, mass: np.ndarray, verdict: Verdict, segment: int) -> SimState:
        """The answer to a probe: the state inside the tick with its mass matrix."""
        if verdict is not Verdict.ACCEPTED:
            return self.state(verdict, segment)
        s, (a, v, acc) = self._probed, self._last.reference
        return SimState(verdict, segment, s.t, s.angle, s.velocity, s.torque, s.saturated,
                        s.tracking_error, a, v, acc, mass)

    def jump(self, t: float, d_omega) -> Verdict:
        """The last tick redone with ω jumping by d_omega (2,) [rad/s] at t (eq. (56))."""
        d = np.asarray(d_omega, float).reshape(2)
        if not (self._in_last_tick(t) and np.all(np.abs(d) <= MAX_JUMP)):
            return Verdict.BAD_REQUEST
        try:
            state = self.backend.jump(t, d)
        except (InputError, ValueError, FloatingPointError):
            return Verdict.BAD_REQUEST
        self._last = _Tick(state, self._last.reference)
        return Verdict.ACCEPTED

    def stop(self) -> StopOutcome | None:
        """The watchdog's stop from the next tick (a client gone mid-swing); None if the
        plan was not moving."""
        if self.executor.moving(self.next_tick):
            return self.executor.stop(self.next_tick)
        return None

    def answer(self, request: SimRequest, segment: int = 0) -> SimState:
        """Carry out one wire request and give the state to send back."""
        args = request.arguments
        if request.op is SimOp.RESET:
            return self.state(self.reset(args[0:2], args[2:10]), segment)
        if request.op is SimOp.TICK:
            return self.state(self.tick(args[0]), segment)
        if request.op is SimOp.PROBE:
            verdict, mass = self.probe(args[0])
            return self.probed(mass, verdict, segment)
        return self.state(self.jump(args[0], args[1:3]), segment)
