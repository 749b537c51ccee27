"""The viewer's input: one swing and the flight around it, as typed values (no dicts).

A `SwingScene` is what the browser view draws (Jia, Gardner, Mu, IJRR 2019, Sections 5-8):
the arm's joint angles sampled on the 2 ms knots from the switch time t_a through the batting
time t* to the end of the follow-through, the object's pose at the same instants, the estimated
incoming flight with its 1-σ position uncertainty, the predicted post-impact flight, the target
and the planned contact point and normal in Π. Adapters (`wambat.viewer.adapters`) build it from
the demo's throw, a planner's `Plan` or a simulated episode; the viewer reads nothing else.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wambat.config import Target
from wambat.errors import InputError
from wambat.perception.appearance import Appearance
from wambat.validate import finite, finite_array, unit_vector

__all__ = ["KNOT", "FlightPath", "SwingScene", "TargetPlacement"]

KNOT = 2.0e-3  # [s] the arm link's control period: the swing's samples are its knots
_KNOT_TOL = 1e-9  # [s] tolerance on the spacing of the samples


def _frozen_array(name: str, value: object, shape: tuple[int, ...] | None = None) -> np.ndarray:
    out = np.array(finite_array(name, value, shape), dtype=float)
    out.setflags(write=False)
    return out


@dataclass(frozen=True)
class FlightPath:
    """A flight in Π: positions (N, 2) [m] at times t (N,) [s], optional 1-σ (N, 2) [m]."""

    t: np.ndarray
    position: np.ndarray
    sigma: np.ndarray | None = None
    label: str = ""

    def __post_init__(self) -> None:
        t = _frozen_array("t", self.t)
        if t.ndim != 1 or len(t) < 2 or np.any(np.diff(t) <= 0):
            raise InputError(f"t = {t!r} must be increasing times, at least two")
        object.__setattr__(self, "t", t)
        p = _frozen_array("position", self.position)
        if p.shape != (len(t), 2):
            raise InputError(f"position of shape {p.shape} must be ({len(t)}, 2), one per time")
        object.__setattr__(self, "position", p)
        if self.sigma is not None:
            s = _frozen_array("sigma", self.sigma)
            if s.shape != p.shape or np.any(s < 0):
                raise InputError(f"sigma of shape {s.shape} must be {p.shape}, non-negative")
            object.__setattr__(self, "sigma", s)


@dataclass(frozen=True)
class TargetPlacement:
    """An experiment's target (`config/experiments.toml`) placed at x along its line [m]."""

    target: Target
    x: float

    def __post_init__(self) -> None:
        finite("x", self.x)
        lo, hi = self.target.x_range
        if not lo <= self.x <= hi:
            raise InputError(f"target x = {self.x!r} must lie in the {self.target.name} "
                             f"target's x_range [{lo}, {hi}]")

    @property
    def point(self) -> np.ndarray:
        """The target's reference point d = (x, y) (2,) [m] (the board's centre, ...)."""
        return np.array([self.x, self.target.y])


@dataclass(frozen=True)
class SwingScene:
    """One swing and its flight, sampled on the 2 ms knots.

    t: (K,) [s] sample times, spaced `KNOT`, from t_a (t[0]) to the end of the follow-through;
    phi: (K, 2) the paper's joint angles (φ1, φ2) [rad]; object_position: (K, 2) [m] and
    object_angle: (K,) θ_o [rad], the object's pose in Π at the same times; t_star: batting
    time [s]; contact_point (2,) [m] and contact_normal (2,) (unit, into the object) at t*;
    side: +1 front face, -1 back face; incoming: the estimated flight up to t* (with σ);
    outgoing: the predicted flight after t*; source: what produced the scene. A scene without
    a strike (a simulated throw that was never hit) has t_star, contact_point, contact_normal
    and outgoing all None.
    """

    t: np.ndarray
    phi: np.ndarray
    object_position: np.ndarray
    object_angle: np.ndarray
    t_star: float | None
    contact_point: np.ndarray | None
    contact_normal: np.ndarray | None
    side: int
    appearance: Appearance
    target: TargetPlacement
    incoming: FlightPath
    outgoing: FlightPath | None
    source: str = ""

    def __post_init__(self) -> None:
        t = _frozen_array("t", self.t)
        if t.ndim != 1 or len(t) < 2:
            raise InputError(f"t of shape {t.shape} must hold at least two sample times")
        if np.max(np.abs(np.diff(t) - KNOT)) > _KNOT_TOL:
            raise InputError(f"t must be spaced by the knot {KNOT} s; steps range "
                             f"{np.min(np.diff(t))!r}..{np.max(np.diff(t))!r}")
        object.__setattr__(self, "t", t)
        k = len(t)
        object.__setattr__(self, "phi", _frozen_array("phi", self.phi, (k, 2)))
        object.__setattr__(self, "object_position",
                           _frozen_array("object_position", self.object_position, (k, 2)))
        object.__setattr__(self, "object_angle",
                           _frozen_array("object_angle", self.object_angle, (k,)))
        if self.side not in (1, -1):
            raise InputError(f"side = {self.side!r} must be +1 (front) or -1 (back)")
        strike = (self.t_star, self.contact_point, self.contact_normal, self.outgoing)
        if all(x is None for x in strike):
            return
        if any(x is None for x in strike):
            raise InputError("t_star, contact_point, contact_normal and outgoing must be given "
                             "together (a strike) or all be None (no strike); got None for "
                             + ", ".join(n for n, x in zip(("t_star", "contact_point",
                                                            "contact_normal", "outgoing"),
                                                           strike, strict=True) if x is None))
        finite("t_star", self.t_star)
        if not t[0] <= self.t_star <= t[-1]:
            raise InputError(f"t_star = {self.t_star!r} must lie in [t_a, t_end] = "
                             f"[{t[0]}, {t[-1]}]")
        object.__setattr__(self, "contact_point",
                           _frozen_array("contact_point", self.contact_point, (2,)))
        normal = np.array(unit_vector("contact_normal", self.contact_normal), dtype=float)
        normal.setflags(write=False)
        object.__setattr__(self, "contact_normal", normal)

    @property
    def t_a(self) -> float:
        """The switch time t_a [s]: the first sample."""
        return float(self.t[0])

    @property
    def t_end(self) -> float:
        """The end of the follow-through [s]: the last sample."""
        return float(self.t[-1])

    @property
    def struck(self) -> bool:
        """Whether the scene has a strike (t*, contact, outgoing flight)."""
        return self.t_star is not None

    def index_at(self, time: float) -> int:
        """Index of the sample nearest `time` [s] (clipped to [t_a, t_end])."""
        finite("time", time)
        return int(np.clip(round((time - self.t_a) / KNOT), 0, len(self.t) - 1))
