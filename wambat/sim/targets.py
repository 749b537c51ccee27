"""Targets of Section 8 and how a batted flight is judged (`config/experiments.toml`).

World frame at J1, x right, y up [m]; a target stands at `x` along its line at height `y`.

- board (ball): a hanging vertical board, its centre at (x, y), height 0.24: a hit when the
  ball's centre crosses the board's plane x within the board's height plus the ball's radius
  while moving towards it (+x);
- pins (dumbbell): three toy pins side by side in Π, the middle one's centre of mass at
  (x, y), each a rectangle of the pin's width and height, `spacing` apart: a hit when the
  dumbbell's true shape touches a pin before falling below the pins' base;
- net (square): an opening of 0.22 centred at (x, y), horizontal in Π: a hit when the
  square's centre passes downwards through the opening;
- rings (ball): rings of radii 0.1, 0.2, 0.3 on the floor around (x, y): the landing point is
  where the ball's lowest point reaches the floor; a hit is inside the largest ring (the
  paper's 25 of 37), the ring reached is reported.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wambat.config import Target
from wambat.errors import InputError
from wambat.sim.flight import FlightSegment
from wambat.sim.shapes import Polygon, Shape, distance, place

__all__ = ["Judgement", "judge", "pin_rectangles"]

SAMPLE_STEP = 1e-3   # [s] sampling of the post-impact flight


@dataclass(frozen=True)
class Judgement:
    """The outcome at the target."""

    success: bool
    point: tuple[float, float] | None   # crossing or landing point [m]; None: never reached
    miss: float                         # [m] signed distance from the target's centre
    ring: int | None = None             # rings: index of the smallest ring reached
    reason: str = ""

    def record(self) -> dict:
        return {"success": self.success, "point": None if self.point is None else list(self.point),
                "miss": self.miss, "ring": self.ring, "reason": self.reason}


def pin_rectangles(target: Target, x: float) -> Shape:
    """The three pins as rectangles (Π), the middle one's centre at (x, target.y)."""
    w, h, gap = (float(target.size[k]) for k in ("width", "height", "spacing"))
    out = []
    for k in (-1, 0, 1):
        cx = x + k * (w + gap)
        lo, hi = target.y - h / 2, target.y + h / 2
        out.append(Polygon(np.array([[cx - w / 2, lo], [cx + w / 2, lo], [cx + w / 2, hi],
                                     [cx - w / 2, hi]])))
    return tuple(out)


def _crossing(t: np.ndarray, value: np.ndarray, sign: float) -> int | None:
    """First index k with value[k] and value[k+1] on the two sides of 0, moving by `sign`."""
    s = sign * value
    idx = np.flatnonzero((s[:-1] < 0.0) & (s[1:] >= 0.0))
    return int(idx[0]) if idx.size else None


def _interp(y: np.ndarray, k: int, a: float, b: float) -> np.ndarray:
    f = 0.0 if b == a else -a / (b - a)
    return y[k] + f * (y[k + 1] - y[k])


def judge(target: Target, x: float, flight: FlightSegment, shape: Shape,
          radius: float) -> Judgement:
    """Judge the post-impact flight against the target placed at x (see the docstring).

    shape: the object's body-frame shape; radius: its bounding radius [m].
    """
    t = np.arange(flight.start.t, flight.t_end, SAMPLE_STEP)
    y = flight.states(t)  # (T, 6)
    kind = target.kind
    if kind == "board":
        k = _crossing(t, y[:, 0] - x, +1.0)
        if k is None:
            return Judgement(False, None, math.inf, reason="never reached the board's plane")
        p = _interp(y, k, y[k, 0] - x, y[k + 1, 0] - x)
        miss = float(p[1] - target.y)
        half = float(target.size["height"]) / 2 + radius
        return Judgement(abs(miss) <= half, (x, float(p[1])), miss)
    if kind == "net":
        k = _crossing(t, target.y - y[:, 1], +1.0)
        if k is None:
            return Judgement(False, None, math.inf, reason="never fell to the net's opening")
        p = _interp(y, k, target.y - y[k, 1], target.y - y[k + 1, 1])
        miss = float(p[0] - x)
        return Judgement(abs(miss) <= float(target.size["opening"]) / 2, (float(p[0]), target.y),
                         miss)
    if kind == "rings":
        floor = target.y + radius
        k = _crossing(t, floor - y[:, 1], +1.0)
        if k is None:
            return Judgement(False, None, math.inf, reason="never landed")
        p = _interp(y, k, floor - y[k, 1], floor - y[k + 1, 1])
        miss = float(p[0] - x)
        radii = sorted(float(r) for r in target.size["radii"])
        ring = next((i for i, r in enumerate(radii) if abs(miss) <= r), None)
        return Judgement(ring is not None, (float(p[0]), target.y), miss, ring)
    if kind == "pins":
        pins = pin_rectangles(target, x)
        base = target.y - float(target.size["height"]) / 2
        for k in range(len(t)):
            if y[k, 1] + radius < base:
                break
            if abs(y[k, 0] - x) > 0.3 + radius or y[k, 1] - radius > base + 1.0:
                continue
            c = distance(place(shape, y[k, :2], y[k, 4]), pins)
            if c.gap <= 0.0:
                return Judgement(True, (float(y[k, 0]), float(y[k, 1])), float(y[k, 0] - x))
        k = _crossing(t, base - y[:, 1], +1.0)
        land = None if k is None else float(y[k, 0])
        return Judgement(False, None if land is None else (land, base),
                         math.inf if land is None else land - x, reason="missed the pins")
    raise InputError(f"target kind = {kind!r} must be one of board, pins, net, rings")
