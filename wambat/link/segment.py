"""What the link carries and the arm executes: piecewise-polynomial motions of both joints.

A streamed `SwingSegment` is the planner's quartic (59) of each joint,

    θ_k(t) = c0 + c1 s + c2 s² + c3 s³ + c4 s⁴,  s = t − t_a ∈ [0, t* − t_a],   eq. (59)

followed by the *follow-through*: after the strike at t* each joint stops along the arm's one
law, the time-optimal jerk-limited stop to rest (`wambat.trajectory.follow_through`: from
θ, θ̇, θ̈ at t* to θ̇ = θ̈ = 0 within the joint's acceleration and jerk limits, at most three
phases of constant jerk; the paper stops its account at t*, so the follow-through is this
project's), and then holds. The segment's T_f is the time by which the arm must be at rest:
the law's stop when it is done by then (`segment_with_follow_through` sends exactly its
duration), else the stop cut at T_f, which does not end at rest and which the arm's check
refuses (`NOT_AT_REST`). The arm's side turns every segment, the watchdog's stop and the
initial hold into one `Motion` (absolute start time, piece break times, (k, 2, 5)
coefficients), which it samples at its 500 Hz ticks and checks before running.

Shapes: coefficients (2, 5) per segment [rad/s^i], rows J1, J2; times in seconds of the arm's
clock; samples (2,) + s.shape [rad, rad/s, rad/s², rad/s³].
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from wambat.config import JointLimits
from wambat.errors import InputError
from wambat.trajectory.follow_through import JointStop, stop_pieces

__all__ = ["Motion", "SwingSegment", "arm_stop_limits", "hold", "rest_coefficients",
           "rest_motion", "stop_motion"]


@functools.cache
def arm_stop_limits() -> tuple[JointLimits, JointLimits]:
    """The configured arm's joint limits (`config/arm.toml`), whose acceleration and jerk
    ranges the follow-through law keeps within (read once)."""
    from wambat.config import load_arm

    joints = load_arm().joints
    return joints[0], joints[1]


def rest_coefficients(angle: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray,
                      duration: float) -> np.ndarray:
    """(..., 5) quartic from (θ, θ̇, θ̈) at s = 0 to θ̇ = θ̈ = 0 at s = T = duration.

    Five conditions, five coefficients: c0 = θ, c1 = ω, c2 = ψ/2 and, from θ̇(T) = θ̈(T) = 0,
    c3 = −ω/T² − 2ψ/(3T), c4 = (ω + ψT/2)/(2T³) (derived here; tested against a linear solve).
    """
    T = float(duration)
    theta, omega, psi = (np.asarray(v, dtype=float) for v in (angle, velocity, acceleration))
    out = np.empty(np.broadcast_shapes(theta.shape, omega.shape, psi.shape) + (5,))
    out[..., 0], out[..., 1], out[..., 2] = theta, omega, 0.5 * psi
    out[..., 3] = -omega / T**2 - 2.0 * psi / (3.0 * T)
    out[..., 4] = (omega + 0.5 * psi * T) / (2.0 * T**3)
    return out


def _evaluate(c: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, ...]:
    """θ, θ̇, θ̈, jerk of quartics with coefficients c (..., 5) at local times s (...)."""
    c0, c1, c2, c3, c4 = (c[..., i] for i in range(5))
    angle = (((c4 * s + c3) * s + c2) * s + c1) * s + c0
    velocity = ((4.0 * c4 * s + 3.0 * c3) * s + 2.0 * c2) * s + c1
    acceleration = (12.0 * c4 * s + 6.0 * c3) * s + 2.0 * c2
    jerk = 24.0 * c4 * s + 6.0 * c3
    return angle, velocity, acceleration, jerk


@dataclass(frozen=True)
class Motion:
    """Both joints' reference from `t0`: quartic pieces, then a hold at the last angle.

    t0: arm time of the start [s]; breaks: (k + 1,) piece boundaries from t0 [s], breaks[0] = 0;
    coefficients: (k, 2, 5) of each piece in its own local time. With k = 0 (a `hold`) the
    final angle is `hold_angle` (2,). After the last break the joints hold still (the last
    piece must end at rest; `wambat.link.safety` checks that it does).
    """

    t0: float
    breaks: np.ndarray
    coefficients: np.ndarray
    hold_angle: np.ndarray

    @property
    def duration(self) -> float:
        """Time from t0 to the start of the final hold [s]."""
        return float(self.breaks[-1])

    @property
    def end(self) -> float:
        """Arm time at which the final hold begins [s]."""
        return self.t0 + self.duration

    def at(self, t: float) -> tuple[np.ndarray, ...]:
        """`state` at one arm time t [s] (each (2,)), without the array machinery."""
        s = float(t) - self.t0
        k = len(self.coefficients)
        if k == 0 or s >= self.breaks[-1]:
            return self.hold_angle.copy(), np.zeros(2), np.zeros(2), np.zeros(2)
        i = 0
        while i < k - 1 and s >= self.breaks[i + 1]:
            i += 1
        u = max(s, 0.0) - float(self.breaks[i])
        out = []
        for c0, c1, c2, c3, c4 in self.coefficients[i].tolist():  # per joint: Python floats,
            out.append(((((c4 * u + c3) * u + c2) * u + c1) * u + c0,       # the same IEEE
                        ((4.0 * c4 * u + 3.0 * c3) * u + 2.0 * c2) * u + c1,  # operations as
                        (12.0 * c4 * u + 6.0 * c3) * u + 2.0 * c2,            # `state`
                        24.0 * c4 * u + 6.0 * c3))
        angle, velocity, acceleration, jerk = np.array(out).T                 # each (2,)
        return angle, velocity, acceleration, jerk

    def state(self, t: np.ndarray | float) -> tuple[np.ndarray, ...]:
        """(angle, velocity, acceleration, jerk) at arm times t: each (2,) + t.shape."""
        s = np.asarray(t, dtype=float) - self.t0
        shape = s.shape
        s = s.reshape(-1)
        out = [np.zeros((2, s.size)) for _ in range(4)]
        out[0][:] = self.hold_angle[:, None]
        for i, c in enumerate(self.coefficients):             # few pieces: mask each
            lo, hi = self.breaks[i], self.breaks[i + 1]
            on = (s < hi) & ((s >= lo) | (i == 0))             # before t0: the first piece
            if on.all():
                values = _evaluate(c[:, None, :], np.maximum(s, 0.0) - lo)
                out = [np.array(v) for v in values]
                break
            if on.any():
                values = _evaluate(c[:, None, :], np.maximum(s[on], 0.0) - lo)
                for o, v in zip(out, values, strict=True):
                    o[:, on] = v
        return tuple(o.reshape((2,) + shape) for o in out)


def hold(t0: float, angle: np.ndarray) -> Motion:
    """Standing still at `angle` (2,) [rad] from arm time t0 [s]."""
    a = np.array(angle, dtype=float).reshape(2)
    return Motion(float(t0), np.zeros(1), np.zeros((0, 2, 5)), a)


def rest_motion(t0: float, angle: np.ndarray, velocity: np.ndarray,
                acceleration: np.ndarray, duration: float) -> Motion:
    """From the state (2,) each at t0 to rest in `duration` [s] (`rest_coefficients`)."""
    c = rest_coefficients(angle, velocity, acceleration, duration)       # (2, 5)
    end = _evaluate(c, np.full(2, float(duration)))[0]
    return Motion(float(t0), np.array([0.0, float(duration)]), c[None], end)


def stop_motion(t0: float, angle: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray,
                limits: Sequence[JointLimits] | None = None) -> Motion:
    """The follow-through law's stop (`wambat.trajectory.follow_through.stop_pieces`: each
    joint's time-optimal jerk-limited stop to θ̇ = θ̈ = 0 within its acceleration and jerk
    limits, default `arm_stop_limits()`) from the state (2,) each at arm time t0 [s], as a
    `Motion`: the stop's pieces on common breaks, then a hold at the stop angles. The
    watchdog's stop; the same law as a segment's follow-through (`SwingSegment.motion`)."""
    theta, omega, alpha = (np.asarray(v, dtype=float).reshape(2).tolist()
                           for v in (angle, velocity, acceleration))
    breaks, pieces = stop_pieces(theta, omega, alpha, limits or arm_stop_limits())
    if not pieces:                                   # both joints already at rest
        return hold(t0, np.array(theta))
    u = breaks[-1] - breaks[-2]
    end = [(((c4 * u + c3) * u + c2) * u + c1) * u + c0 for c0, c1, c2, c3, c4 in pieces[-1]]
    return Motion(float(t0), np.array(breaks), np.array(pieces, dtype=float).reshape(-1, 2, 5),
                  np.array(end))


def _ratio(a: float, b: float) -> float:
    """a / b of Python floats with IEEE semantics (±inf or NaN for b = 0), as NumPy divides:
    a follow-through so short that T³ underflows gives infinite coefficients, which the
    arm's check refuses, never a ZeroDivisionError."""
    try:
        return a / b
    except ZeroDivisionError:
        with np.errstate(divide="ignore", invalid="ignore"):
            return float(np.float64(a) / np.float64(b))


@dataclass(frozen=True)
class SwingSegment:
    """One planned swing as the link carries it (see the module docstring).

    t_a: arm time from which it replaces the running motion [s]; t_star: batting time t* [s];
    follow_through: T_f, the time to come to rest after t* [s]; coefficients: (2, 5) c0..c4 of
    eq. (59) per joint in s = t − t_a. The values are not judged here: the arm's side checks
    every segment (`wambat.link.safety.check_motion`) and refuses it with a reason;
    `validated` raises `InputError` for the sender's own use.
    """

    t_a: float
    t_star: float
    follow_through: float
    coefficients: np.ndarray

    def __post_init__(self) -> None:
        c = np.array(self.coefficients, dtype=float)
        if c.shape != (2, 5):
            raise InputError(f"coefficients shape {c.shape} must be (2, 5)")
        c.setflags(write=False)
        object.__setattr__(self, "coefficients", c)
        for name in ("t_a", "t_star", "follow_through"):
            object.__setattr__(self, name, float(getattr(self, name)))

    def validated(self) -> SwingSegment:
        """Self, after checking finite numbers and t_a < t*, T_f > 0 (else InputError)."""
        values = (self.t_a, self.t_star, self.follow_through)
        if not (np.all(np.isfinite(values)) and np.all(np.isfinite(self.coefficients))):
            raise InputError(f"segment (t_a, t*, T_f) = {values}, coefficients "
                             f"{self.coefficients.tolist()} must all be finite")
        if not self.t_star > self.t_a:
            raise InputError(f"t_star = {self.t_star!r} must be > t_a = {self.t_a!r}")
        if not self.follow_through > 0.0:
            raise InputError(f"follow_through = {self.follow_through!r} must be > 0 [s]")
        return self

    @property
    def tau(self) -> float:
        """τ = t* − t_a [s]."""
        return self.t_star - self.t_a

    def _at_t_star(self) -> tuple[list[float], list[float], list[float]]:
        """(θ, θ̇, θ̈) of both joints at t* from the swing's quartic, Python floats."""
        tau = self.tau
        out: tuple[list[float], list[float], list[float]] = ([], [], [])
        for c0, c1, c2, c3, c4 in self.coefficients.tolist():
            out[0].append((((c4 * tau + c3) * tau + c2) * tau + c1) * tau + c0)
            out[1].append(((4.0 * c4 * tau + 3.0 * c3) * tau + 2.0 * c2) * tau + c1)
            out[2].append((12.0 * c4 * tau + 6.0 * c3) * tau + 2.0 * c2)
        return out

    def stops(self, limits: Sequence[JointLimits] | None = None) -> tuple[JointStop, JointStop]:
        """Each joint's follow-through: the law's stop from the swing's (θ, θ̇, θ̈) at t*
        within `limits` (per joint; default `arm_stop_limits()`)."""
        angle, velocity, acceleration = self._at_t_star()
        lim = limits or arm_stop_limits()
        first, second = (JointStop.of(angle[k], velocity[k], acceleration[k], lim[k])
                         for k in range(2))
        return first, second

    def motion(self, limits: Sequence[JointLimits] | None = None) -> Motion:
        """The swing and its follow-through (the law's stop within `limits`, per joint;
        default `arm_stop_limits()`, the computation then kept) as a `Motion` from t_a: the
        swing's piece, then the stop's pieces up to T_f (module docstring)."""
        cached = self.__dict__.get("_motion") if limits is None else None
        if cached is not None:
            return cached
        tau, T = self.tau, self.follow_through
        swing = [tuple(c) for c in self.coefficients.tolist()]
        breaks, follow = stop_pieces(*self._at_t_star(), limits or arm_stop_limits())
        keep = sum(1 for b in breaks[:-1] if b < T)        # the stop's pieces begun before T_f
        ends = [tau] + [tau + b for b in breaks[1:keep]]
        if keep:
            ends.append(tau + min(breaks[keep], T))
        last = ([swing] + follow[:keep])[-1]
        u = ends[-1] - (ends[-2] if len(ends) > 1 else 0.0)
        end = [(((c4 * u + c3) * u + c2) * u + c1) * u + c0 for c0, c1, c2, c3, c4 in last]
        motion = Motion(self.t_a, np.array([0.0] + ends), np.array([swing] + follow[:keep]),
                        np.array(end))
        if limits is None:
            object.__setattr__(self, "_motion", motion)
        return motion
