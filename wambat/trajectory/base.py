"""The interface every joint-trajectory generator implements (Section 5.3 of Jia et al. 2019).

One joint k is replanned at time t_a from its current state (φ_{k,a}, ω_{k,a}, ψ_{k,a}) to
reach the terminal state (φ_k, ω_k) at the batting time t* = t_a + τ, with its angle,
velocity and acceleration (and, for some generators, jerk and torque) inside the limits,
eq. (60). Times are measured from t_a: a trajectory lives on s = t − t_a ∈ [0, τ].

Names (all arrays broadcast over a leading batch shape):

- `JointLimits`: the ranges Φ, Ω, Ψ, jerk and torque of one joint, each (min, max).
- `StartState(angle, velocity, acceleration)`: the state at t_a [rad, rad/s, rad/s²].
- `Terminal(angle, velocity)`: (φ_k, ω_k) at t* [rad, rad/s].
- `Trajectory` (protocol): `.duration`, `.sample(s) -> (angle, velocity, acceleration)`,
  `.jerk(s)` (or None), `.ok`, `.reason`.
- `CheckResult(ok, reason)`: vectorized pass mask and `Violation` bit flags.
- `Generator` (protocol): `plan`, `check`, `reachable_velocities`, `reachable_angles`.
- `validate_problem(...)`: the shared input checks; bad input raises `InputError`.
"""

from __future__ import annotations

import enum
import functools
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from wambat.errors import InputError
from wambat.trajectory.intervals import IntervalUnion
from wambat.validate import (
    array_within,
    batch_size,
    finite_array,
    interval,
    limit_range,
    positive,
)

__all__ = [
    "CheckResult",
    "Generator",
    "IntervalUnion",
    "JointLimits",
    "StartState",
    "Terminal",
    "Trajectory",
    "Violation",
    "validate_limits",
    "validate_problem",
]

from wambat.config import JointLimits  # angle, velocity, acceleration, jerk, torque


class Violation(enum.IntFlag):
    """Why a trajectory fails (bit flags; several may be set). `NONE` = passes."""

    NONE = 0
    ANGLE = 1          # θ leaves Φ somewhere on [t_a, t*] (including θ(t*) = φ_k)
    VELOCITY = 2       # θ̇ leaves Ω (including ω_k itself, eq. (58))
    ACCELERATION = 4   # θ̈ leaves Ψ
    JERK = 8           # the jerk leaves its range
    TORQUE = 16        # a joint torque leaves its range
    DURATION = 32      # the generator cannot reach the terminal state at exactly t*
    SOLVER = 64        # the backend failed (ruckig error, OSQP not solved, ...)


@dataclass(frozen=True)
class StartState:
    """State of one joint at t_a (arrays broadcast over a batch shape).

    angle: (...) φ_{k,a} [rad]; velocity: (...) ω_{k,a} [rad/s]; acceleration: (...)
    ψ_{k,a} [rad/s²].
    """

    angle: np.ndarray | float
    velocity: np.ndarray | float = 0.0
    acceleration: np.ndarray | float = 0.0

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(angle, velocity, acceleration) as float arrays broadcast to one shape."""
        angle, velocity, acceleration = np.broadcast_arrays(
            *(np.asarray(v, dtype=float) for v in (self.angle, self.velocity,
                                                   self.acceleration)))
        return angle, velocity, acceleration


@dataclass(frozen=True)
class Terminal:
    """Terminal state (φ_k, ω_k) at t* [rad, rad/s]; arrays broadcast over a batch shape."""

    angle: np.ndarray | float
    velocity: np.ndarray | float


@dataclass(frozen=True)
class CheckResult:
    """Vectorized outcome of checking many trajectories.

    ok: (...) bool, True where every limit holds; reason: (...) int, `Violation` bit flags
    (0 where ok). `Violation(int(reason[i]))` names them.
    """

    ok: np.ndarray
    reason: np.ndarray

    def reasons(self, index: int | tuple = ()) -> Violation:
        """The `Violation` flags of one element."""
        return Violation(int(np.asarray(self.reason)[index]))


@runtime_checkable
class Trajectory(Protocol):
    """A planned joint trajectory on s = t − t_a ∈ [0, duration] (batched or single).

    `sample(s)` takes times s of shape (m,) (or a scalar) and returns (angle, velocity,
    acceleration), each of shape batch + s.shape [rad, rad/s, rad/s²]; batched trajectories
    should also accept per-element times of shape batch + (m,) (the validator's fine pass
    uses them when they work). `jerk(s)` has the same
    shape [rad/s³], or the method returns None where a generator has no closed-form jerk (the
    validator then differentiates). `ok`/`reason` say whether the trajectory respects every
    limit it was planned under (`Violation` flags); a failed plan is a return value.
    """

    @property
    def duration(self) -> float: ...

    @property
    def ok(self) -> np.ndarray | bool: ...

    @property
    def reason(self) -> np.ndarray | int: ...

    def sample(self, s: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...

    def jerk(self, s: np.ndarray | float) -> np.ndarray | None: ...


@runtime_checkable
class Generator(Protocol):
    """A joint-trajectory generator: the quartic (59), ruckig, or the OSQP MPC.

    All methods take one joint's `StartState` (batched fields broadcast), the duration
    tau = t* − t_a > 0 [s] and its `JointLimits`; bad input raises `InputError`
    (see `validate_problem`).

    - `plan(start, terminal, tau, limits) -> Trajectory`: the trajectory itself (batched where
      the generator allows).
    - `check(start, terminal, tau, limits) -> CheckResult`: whether each (φ_k, ω_k) is reached
      at t* within all limits, vectorized over the broadcast batch of start and terminal.
    - `reachable_velocities(start, tau, limits, phi) -> IntervalUnion`: for each terminal
      angle φ_k (start and phi broadcast to a batch shape S), the set of ω_k that pass
      `check`; shape S. `reachable_angles(start, tau, limits, omega)` is the reverse.
    """

    name: str

    def plan(self, start: StartState, terminal: Terminal, tau: float,
             limits: JointLimits) -> Trajectory: ...

    def check(self, start: StartState, terminal: Terminal, tau: float,
              limits: JointLimits) -> CheckResult: ...

    def reachable_velocities(self, start: StartState, tau: float, limits: JointLimits,
                             phi: np.ndarray | float) -> IntervalUnion: ...

    def reachable_angles(self, start: StartState, tau: float, limits: JointLimits,
                         omega: np.ndarray | float) -> IntervalUnion: ...


def validate_limits(limits: JointLimits, name: str = "limits") -> JointLimits:
    """Check that each range of `limits` has min < max; raises `InputError` naming it.

    Jerk and torque may be infinite (no limit); angle, velocity and acceleration must be
    finite; no end may be NaN.
    """
    for field in ("angle", "velocity", "acceleration"):
        interval(f"{name}.{field}", getattr(limits, field))
    for field in ("jerk", "torque"):
        limit_range(f"{name}.{field}", getattr(limits, field))
    return limits


def _validated_limits(limits: JointLimits) -> None:
    """`validate_limits(limits)`, remembered for limits that passed (frozen, hashable: the
    same ranges pass again); unhashable ones are checked every time."""
    try:
        _limits_passed(limits)
    except TypeError:             # unhashable ranges (lists): no memory
        validate_limits(limits)


@functools.lru_cache(maxsize=64)
def _limits_passed(limits: JointLimits) -> bool:
    validate_limits(limits)       # raises (and is then not remembered) for bad ranges
    return True


def validate_problem(start: StartState, tau: float, limits: JointLimits,
                     terminal: Terminal | None = None
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Shared input checks of every generator; returns (φ_a, ω_a, ψ_a, tau) as arrays.

    Raises `InputError` naming the value when tau ≤ 0 or non-finite, a start or terminal
    value is not a finite real number (strings, bools, complex raise), the shapes do not
    broadcast or give more than `wambat.validate.MAX_BATCH` elements, a range has min ≥ max,
    or the start state lies outside the limits (the paper assumes it was checked in the
    previous cycle). Terminal states outside the limits are not errors: they fail the check.
    """
    tau = positive("tau", tau)
    _validated_limits(limits)
    phi_a, omega_a, psi_a = (
        array_within(name, value, *rng) for name, value, rng in (
            ("start.angle", start.angle, limits.angle),
            ("start.velocity", start.velocity, limits.velocity),
            ("start.acceleration", start.acceleration, limits.acceleration)))
    arrays = [phi_a, omega_a, psi_a]
    if terminal is not None:
        arrays += [finite_array("terminal.angle", terminal.angle),
                   finite_array("terminal.velocity", terminal.velocity)]
    try:
        size = np.broadcast(*arrays).size      # C-level: cheaper than np.broadcast_shapes
    except ValueError as err:
        shapes = [a.shape for a in arrays]
        raise InputError(f"the start's and terminal's shapes {shapes} do not broadcast") from err
    batch_size("the start and terminal batch", size)
    phi_a, omega_a, psi_a = np.broadcast_arrays(phi_a, omega_a, psi_a)
    return phi_a, omega_a, psi_a, tau
