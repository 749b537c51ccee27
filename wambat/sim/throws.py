"""Throws as in Section 8: from about 4 m to the right of the arm, into its reach.

The paper threw the ball and the dumbbell from a catapult, the square by hand, "a distance of
approximately 4 meters from right to left in the work plane Π", and discarded throws that
left Π or the arm's range. Here a launch state is drawn from ranges (`LaunchRanges`); its
true flight must pass through the batting zone (a ring around J1 in front of the arm,
`BattingZone`) before it falls below the zone; otherwise it is redrawn and counted, as the
paper discarded them. Per-throw generators come from `numpy.random.SeedSequence(seed).spawn`,
so throw k is the same whatever the number of workers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wambat.errors import InputError
from wambat.sim.flight import BodyState, FlightSegment, fly
from wambat.validate import positive_int

__all__ = ["BattingZone", "LaunchRanges", "Throw", "draw_throw", "throw_generators"]

MAX_REDRAWS = 200          # a range that never reaches the zone is an error, not a hang
FLIGHT_HORIZON = 1.6       # [s] how long an incoming flight is followed


@dataclass(frozen=True)
class LaunchRanges:
    """Uniform ranges of a launch [m, m/s, deg, rad/s]; spin of either sign."""

    x: tuple[float, float] = (3.8, 4.2)
    y: tuple[float, float] = (-0.2, 0.4)
    speed: tuple[float, float] = (6.0, 8.0)
    elevation_deg: tuple[float, float] = (15.0, 40.0)
    spin: tuple[float, float] = (0.0, 0.0)

    @classmethod
    def for_object(cls, name: str) -> LaunchRanges:
        """Catapult for the ball and the dumbbell, by hand for the square (Fig. 5's spins)."""
        spins = {"pingpong": (0.0, 0.0), "dumbbell": (8.0, 15.0), "square": (5.0, 12.0)}
        if name not in spins:
            raise InputError(f"object = {name!r} must be one of {', '.join(spins)}")
        return cls(spin=spins[name])


@dataclass(frozen=True)
class BattingZone:
    """Where a throw must pass: J1-distance in [r_min, r_max], x in [x_min, x_max],
    y in [y_min, y_max] [m] (in front of the arm, where its bat reaches)."""

    r_min: float = 0.45
    r_max: float = 0.95
    x_min: float = 0.2
    x_max: float = 0.4
    y_min: float = 0.0
    y_max: float = 0.7

    def inside(self, p: np.ndarray) -> np.ndarray:
        """Mask (...) of positions p (..., 2) inside the zone."""
        r = np.linalg.norm(p, axis=-1)
        return ((r >= self.r_min) & (r <= self.r_max) & (p[..., 0] >= self.x_min)
                & (p[..., 0] <= self.x_max) & (p[..., 1] >= self.y_min)
                & (p[..., 1] <= self.y_max))


@dataclass(frozen=True)
class Throw:
    """One accepted throw: its launch state, its incoming flight and the redraws it took."""

    index: int
    launch: BodyState
    flight: FlightSegment
    redraws: int
    zone_time: float        # [s] first time inside the batting zone


def throw_generators(seed: int, n: int) -> list[np.random.Generator]:
    """n independent generators spawned from `seed` (throw k's is the same for every n ≥ k)."""
    n = positive_int("throws", n)
    return [np.random.default_rng(s) for s in np.random.SeedSequence(int(seed)).spawn(n)]


def _launch(rng: np.random.Generator, r: LaunchRanges) -> BodyState:
    speed = rng.uniform(*r.speed)
    elev = math.radians(rng.uniform(*r.elevation_deg))
    spin = rng.uniform(*r.spin) * rng.choice([-1.0, 1.0])
    angle = rng.uniform(-math.pi, math.pi)
    return BodyState(0.0, np.array([rng.uniform(*r.x), rng.uniform(*r.y)]),
                     speed * np.array([-math.cos(elev), math.sin(elev)]), angle, float(spin))


def draw_throw(rng: np.random.Generator, index: int, e_d: float, e_m: float,
               decay_time: float, ranges: LaunchRanges, zone: BattingZone | None = None,
               frame_step: float = 1.0 / 142.0) -> Throw:
    """Draw launches until one's true flight enters the zone; the rest are counted."""
    zone = zone or BattingZone()
    t = np.arange(0.0, FLIGHT_HORIZON, frame_step / 2)
    for redraws in range(MAX_REDRAWS):
        start = _launch(rng, ranges)
        flight = fly(start, FLIGHT_HORIZON, e_d, e_m, decay_time)
        inside = zone.inside(flight.states(t)[:, :2])
        if inside.any():
            return Throw(index, start, flight, redraws, float(t[np.argmax(inside)]))
    raise InputError(f"no launch from {ranges} reached the batting zone {zone} "
                     f"in {MAX_REDRAWS} draws")
