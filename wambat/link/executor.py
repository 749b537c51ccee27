"""The arm side's motion plan: checked segments replacing each other, and the watchdog's stop.

`Executor` is the logic of the arm server without sockets or clocks (so tests can run it
faster than real time): it holds the running `Motion`, answers `reference(t)` at each 500 Hz
tick, installs a received segment from its t_a after `check_segment` (as ros2_control's
joint trajectory controller replaces a running trajectory from the new one's start time),
and on `stop(t)` replaces the rest of the plan with the fastest rest motion from the
reference state at t that passes the same checks (a bounded deceleration: every limit of
`SafetyLimits` holds along it). If no duration of `STOP_DURATIONS` shorter than what remains
of the running motion passes, the running motion is kept: it was checked before it ran and
ends at rest within the limits.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wambat.link.protocol import Verdict
from wambat.link.safety import (
    DEFAULT_METHOD,
    SafetyCheck,
    SafetyLimits,
    check_motion,
    check_segment,
)
from wambat.link.segment import Motion, SwingSegment, hold, rest_motion

__all__ = ["STOP_DURATIONS", "Executor", "StopOutcome"]

STOP_DURATIONS = tuple(np.round(0.05 * 1.25 ** np.arange(20), 4))   # [s] 0.05 ... 3.5 tried
MOVING = 1e-9   # |velocity|, |acceleration| above which the reference counts as moving


@dataclass(frozen=True)
class StopOutcome:
    """What `stop` did: time to rest [s] (0: already at rest), when the arm is at rest
    [arm time, s], and whether the running motion was kept (it came to rest sooner)."""

    duration: float
    end: float
    kept: bool = False


class Executor:
    """The running reference of both joints (not thread-safe: the server holds a lock).

    arm: `wambat.model.arm.Arm`; limits: `SafetyLimits`; angle: (2,) the arm's pose at
    t0 [rad], held until the first segment; method: the check (`safety.METHODS`).
    """

    def __init__(self, arm, limits: SafetyLimits, angle: np.ndarray, t0: float = 0.0,
                 method: str = DEFAULT_METHOD):
        self.arm = arm
        self.limits = limits
        self.method = method
        self._pieces: list[Motion] = [hold(t0, angle)]
        self.accepted = 0
        self.stops = 0

    # ------------------------------------------------------------------ reading
    def _motion_at(self, t: float) -> Motion:
        for motion in reversed(self._pieces):
            if motion.t0 <= t:
                return motion
        return self._pieces[0]

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(angle, velocity, acceleration) (2,) each of the plan at arm time t [s]."""
        angle, velocity, acceleration, _ = self._motion_at(t).at(t)
        return angle, velocity, acceleration

    def moving(self, t: float) -> bool:
        """Whether the plan moves at or after t (not yet in its final hold)."""
        last = self._pieces[-1]
        return bool(len(last.coefficients)) and last.end > t

    @property
    def end(self) -> float:
        """Arm time from which the plan holds still [s]."""
        return self._pieces[-1].end

    # ------------------------------------------------------------------ changing
    def _install(self, motion: Motion) -> None:
        self._pieces = [m for m in self._pieces if m.t0 < motion.t0] + [motion]

    def prune(self, t: float) -> None:
        """Forget motions that ended before arm time t (keep the one running at t)."""
        while len(self._pieces) > 1 and self._pieces[1].t0 <= t:
            self._pieces.pop(0)

    def submit(self, segment: SwingSegment, now: float) -> SafetyCheck:
        """Check `segment` against the plan's reference at its t_a; install it if it passes.

        now: arm time of the next control tick [s]; t_a must not precede it.
        """
        reference = (self.reference(segment.t_a) if np.isfinite(segment.t_a)
                     else (np.zeros(2),) * 3)
        result = check_segment(self.arm, segment, reference, now, self.limits, self.method)
        if result.ok:
            self._install(segment.motion())
            self.accepted += 1
        return result

    def install_accepted(self, segment: SwingSegment) -> None:
        """Install a segment the arm has already accepted, without checking it again: for a
        client's copy of the arm's plan (the same references, bit for bit); the arm itself
        only installs through `submit`."""
        self._install(segment.motion())

    def stop(self, t: float) -> StopOutcome:
        """Bring the arm to rest from arm time t: the shortest passing rest motion."""
        angle, velocity, acceleration = self.reference(t)
        if max(np.max(np.abs(velocity)), np.max(np.abs(acceleration))) <= MOVING:
            self._install(hold(t, angle))
            return StopOutcome(0.0, t)
        for duration in STOP_DURATIONS:
            if t + duration >= self.end:
                break
            motion = rest_motion(t, angle, velocity, acceleration, float(duration))
            if check_motion(self.arm, motion, self.limits, self.method).verdict is \
                    Verdict.ACCEPTED:
                self._install(motion)
                self.stops += 1
                return StopOutcome(float(duration), motion.end)
        return StopOutcome(self.end - t, self.end, kept=True)
