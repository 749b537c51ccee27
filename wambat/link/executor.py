"""The arm side's motion plan: checked segments replacing each other, and the watchdog's stop.

`Executor` is the logic of the arm server without sockets or clocks (so tests can run it
faster than real time): it holds the running `Motion`, answers `reference(t)` at each 500 Hz
tick, installs a received segment from its t_a after `check_segment` (as ros2_control's
joint trajectory controller replaces a running trajectory from the new one's start time),
and on `stop(t)` replaces the rest of the plan with the arm's one stop law from the
reference state at t: the follow-through law (`wambat.trajectory.follow_through`, the
time-optimal jerk-limited stop within each joint's acceleration and jerk limits; the law the
planner's stop constraint and the simulated arm use; `segment.stop_motion`), checked whole
by the same checks as a segment (every limit of `SafetyLimits`, the joint stops, the
torques at every tick, at rest at the end) before it is installed. If it fails them, or if
the running motion comes to rest no later, the running motion is kept: it was checked
before it ran and ends at rest within the limits (the hold fallback); every segment accepted
for a later t_a is dropped then, so nothing that has not started runs after a stop.

`submit_message` is `submit` on a segment message's bytes (authenticated) by the compiled
checks of `wambat.link.segment_check`, the server's fast path: the same checks and verdicts,
the same motion installed; a refusal asks the reference `submit`'s checks for the readable
detail.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

from wambat.link.protocol import HEADER, Verdict, parse
from wambat.link.safety import (
    DEFAULT_METHOD,
    SafetyCheck,
    SafetyLimits,
    _kernel_parameters,
    check_motion,
    check_segment,
)
from wambat.link.segment import Motion, SwingSegment, hold, stop_motion
from wambat.link.segment_check import (
    MOTION_BREAKS,
    MOTION_PIECES,
    OUT,
    OUT_CODE,
    OUT_VALUE,
    check_segment_message,
    limits_config,
    stop_magnitudes,
)

__all__ = ["Executor", "StopOutcome"]

MOVING = 1e-9   # |velocity|, |acceleration| above which the reference counts as moving
ACCEPTED = SafetyCheck(Verdict.ACCEPTED)
_T_A = struct.Struct("<d")      # a segment's t_a, the body's first f64


@dataclass(frozen=True)
class StopOutcome:
    """What `stop` did: time to rest [s] (0: already at rest), when the arm is at rest
    [arm time, s], whether the running motion was kept (it came to rest no later, or the
    law's stop failed the checks) and, if so, why the law's stop was not taken ("" when it
    was)."""

    duration: float
    end: float
    kept: bool = False
    reason: str = ""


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
        self.config = limits_config(limits, _kernel_parameters(arm.planar))  # the kernels'
        self._out = np.zeros(OUT)                         # the kernel's output, reused
        self._stops = stop_magnitudes()                   # the follow-through law's (A, J)
        self._motion = (np.zeros(MOTION_BREAKS), np.zeros((MOTION_PIECES, 2, 5)),
                        np.zeros(2))                      # the fast path's motion buffers
        self.accepted = 0
        self.stops = 0
        self.disagreements = 0      # fast-path refusals the reference check would accept

    # ------------------------------------------------------------------ reading
    def _index_at(self, t: float) -> int:
        for i in range(len(self._pieces) - 1, -1, -1):
            if self._pieces[i].t0 <= t:
                return i
        return 0

    def _motion_at(self, t: float) -> Motion:
        return self._pieces[self._index_at(t)]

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

    def submit_message(self, message: np.ndarray, offset: int, now: float) -> SafetyCheck:
        """`submit` of the segment message at `message[offset:]` (uint8 array over the
        receive buffer; framing and HMAC already verified) by the compiled checks
        (`wambat.link.segment_check.check_segment_message`): finiteness, timing and
        continuity on the bytes, then the segment's `Motion` (`SwingSegment.motion`, built
        by the kernel) checked whole; installed from t_a if it passes. now: arm time of the
        next control tick [s]."""
        t_a = _T_A.unpack_from(message.data, offset + HEADER.size)[0]
        run = self._pieces[self._index_at(t_a) if t_a == t_a else 0]   # NaN: refused anyway
        breaks, coefficients, end = self._motion
        verdict, k = check_segment_message(message, offset, now, run.t0, run.breaks,
                                           np.ascontiguousarray(run.coefficients),
                                           run.hold_angle, self.config, self._stops,
                                           self._out, breaks, coefficients, end)
        if verdict == 0:                  # `SwingSegment.motion()`, from the kernel's arrays
            self._install(Motion(t_a, breaks[:k + 1].copy(), coefficients[:k].copy(),
                                 end.copy()))
            self.accepted += 1
            return ACCEPTED
        return self._refusal(Verdict(verdict), message, offset, now)

    def _refusal(self, verdict: Verdict, message: np.ndarray, offset: int,
                 now: float) -> SafetyCheck:
        """The reference check's detail for a fast-path refusal (and its verdict, which must
        be the same: if it is not, the segment stays refused and the disagreement counted)."""
        decoded = parse(message.data[offset:])
        assert not isinstance(decoded, Verdict) and isinstance(decoded.content, SwingSegment)
        segment = decoded.content
        reference = (self.reference(segment.t_a) if np.isfinite(segment.t_a)
                     else (np.zeros(2),) * 3)
        result = check_segment(self.arm, segment, reference, now, self.limits, self.method)
        if result.verdict is verdict:
            return result
        self.disagreements += 1
        code, value = int(self._out[OUT_CODE]), float(self._out[OUT_VALUE])
        return SafetyCheck(verdict, f"compiled check: {verdict.name} (code {code}, value "
                                    f"{value:.6g}); reference check: {result.verdict.name} "
                                    f"{result.detail}")

    def install_accepted(self, segment: SwingSegment) -> None:
        """Install a segment the arm has already accepted, without checking it again: for a
        client's copy of the arm's plan (the same references, bit for bit); the arm itself
        only installs through `submit`."""
        self._install(segment.motion())

    def stop(self, t: float) -> StopOutcome:
        """Bring the arm to rest from arm time t [s]: the follow-through law's stop from the
        reference state at t, checked whole before it is installed (module docstring)."""
        angle, velocity, acceleration = self.reference(t)
        if max(np.max(np.abs(velocity)), np.max(np.abs(acceleration))) <= MOVING:
            self._install(hold(t, angle))
            return StopOutcome(0.0, t)
        motion = stop_motion(t, angle, velocity, acceleration)
        running = self._motion_at(t)
        if motion.end >= running.end:
            return self.keep_running(t, "the running motion is at rest no later")
        check = check_motion(self.arm, motion, self.limits, self.method)
        if not check.ok:
            return self.keep_running(t, f"the law's stop fails: {check.verdict.name} "
                                         f"{check.detail}")
        self._install(motion)
        self.stops += 1
        return StopOutcome(motion.duration, motion.end)

    def keep_running(self, t: float, reason: str) -> StopOutcome:
        """The stop's fallback: the motion running at t runs on to its own end at rest (it was
        checked whole before it ran); every segment accepted for a later t_a is dropped, so
        nothing that has not started yet runs after a stop."""
        self._pieces = [m for m in self._pieces if m.t0 <= t]
        running = self._motion_at(t)
        return StopOutcome(running.end - t, running.end, kept=True, reason=reason)
