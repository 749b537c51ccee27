"""The object's true flight: eq. (35) for a planar rigid body whose spin decays.

State y = (x, y, v_x, v_y, θ_o, ω_o) in Π [m, m/s, rad, rad/s]:
ṗ = v, v̇ = (0, −g) − e_d ‖v‖ v + e_m ω_o v⊥ (eq. 35), θ̇_o = ω_o, ω̇_o = −ω_o / τ
(τ = ∞: constant spin, eq. (35) exactly as `wambat.model.flight.simulate_reference`).
Integrated by DOP853 at the reference tolerances with dense output, one `FlightSegment`
per free flight (a strike starts a new segment from the post-impact state).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from wambat.config import GRAVITY
from wambat.errors import InputError, NumericalError
from wambat.model.flight import acceleration
from wambat.model.flight.dynamics import REFERENCE_ATOL, REFERENCE_RTOL
from wambat.validate import finite, finite_array

__all__ = ["BodyState", "FlightSegment", "fly"]


@dataclass(frozen=True)
class BodyState:
    """The object's pose and velocity at time t."""

    t: float                 # [s]
    position: np.ndarray     # (2,) [m]
    velocity: np.ndarray     # (2,) [m/s]
    angle: float             # θ_o [rad], continuous
    spin: float              # ω_o [rad/s]

    def vector(self) -> np.ndarray:
        """(6,) (x, y, v_x, v_y, θ_o, ω_o)."""
        return np.concatenate([self.position, self.velocity, [self.angle, self.spin]])

    def record(self) -> dict:
        return {"position": self.position.tolist(), "velocity": self.velocity.tolist(),
                "angle": self.angle, "spin": self.spin}


@dataclass(frozen=True)
class FlightSegment:
    """A free flight from `start` over [start.t, t_end], evaluable anywhere on it."""

    start: BodyState
    t_end: float
    e_d: float
    e_m: float
    decay_time: float
    _solution: object = None

    def state(self, t: float) -> BodyState:
        """The true state at t ∈ [start.t, t_end] [s]."""
        t = float(t)
        if not self.start.t - 1e-12 <= t <= self.t_end + 1e-12:
            raise InputError(f"t = {t!r} lies outside the segment [{self.start.t}, {self.t_end}]")
        if t == self.start.t or self._solution is None:
            return self.start
        y = self._solution(t)  # type: ignore[operator]
        return BodyState(t, y[:2].copy(), y[2:4].copy(), float(y[4]), float(y[5]))

    def states(self, t: np.ndarray) -> np.ndarray:
        """(T, 6) states at times t (T,) inside the segment."""
        t = np.asarray(t, dtype=float)
        if self._solution is None:
            return np.broadcast_to(self.start.vector(), t.shape + (6,)).copy()
        return np.asarray(self._solution(t)).T  # type: ignore[operator]


def fly(start: BodyState, duration: float, e_d: float, e_m: float,
        decay_time: float = math.inf, g: float = GRAVITY) -> FlightSegment:
    """Integrate the rigid body's flight from `start` for `duration` ≥ 0 [s]."""
    finite("duration", duration)
    if duration < 0.0:
        raise InputError(f"duration = {duration!r} must be >= 0")
    finite_array("start", start.vector(), shape=(6,))
    if not decay_time > 0.0:
        raise InputError(f"decay_time = {decay_time!r} must be > 0 (inf: no decay)")
    rate = 0.0 if math.isinf(decay_time) else 1.0 / decay_time

    def rhs(_t, y):
        a = acceleration(y[2:4], y[5], e_d, e_m, g)  # eq. (35)
        return np.array([y[2], y[3], a[0], a[1], y[5], -rate * y[5]])

    t0, t1 = start.t, start.t + float(duration)
    if duration == 0.0:
        return FlightSegment(start, t1, e_d, e_m, decay_time)
    sol = solve_ivp(rhs, (t0, t1), start.vector(), method="DOP853", rtol=REFERENCE_RTOL,
                    atol=REFERENCE_ATOL, dense_output=True)
    if not sol.success:  # pragma: no cover - smooth dynamics; an internal guard
        raise NumericalError(f"true flight integration failed: {sol.message}")
    return FlightSegment(start, t1, e_d, e_m, decay_time, sol.sol)
