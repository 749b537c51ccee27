"""The objects' boundaries γ(s) in the work plane and the contact samples of Sections 4.3 and 6.

Each object of Fig. 4(a) is a closed convex curve in its body frame (centre of mass at the
origin), traversed counterclockwise and parameterized by arc length s ∈ [0, L) [m]:

- ball: a circle of radius r;
- dumbbell: the convex hull of its two balls and bar (footnote 6) — the rod is thinner than
  the balls, so the hull is a stadium: two half circles of radius r about (±d, 0) joined by
  the segments y = ±r (d from `wambat.model.objects.dumbbell_ball_offset`);
- square: the cork's square face of edge a (its corners have no normal; the samples avoid them).

The body x axis is the object's measured orientation θ_o (the dumbbell's axis towards its
orange ball). At the batting time the object's centre o_o is at p(t*) and its rotation R(θ_o):
the contact c = o_o + R γ(s), r_o = c − o_o = R γ(s), and the normal into the object
n̂(s) = R (−γ'_y, γ'_x) / ‖γ'‖ (Section 4.3).

The planner samples contacts by the normal's direction (`contact_samples`, `support`): for a
flat bat a normal direction fixes the contact point, which for the smooth arcs is the γ(s) of
that normal (so s and the normal angle are the same parameter there) and for the square's
corners covers the whole normal cone (a corner strikes with the bat's normal).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from wambat.errors import InputError
from wambat.model.objects import dumbbell_ball_offset

__all__ = ["Boundary", "ContactSamples", "boundary_of", "contact_samples", "support"]


@dataclass(frozen=True)
class _Piece:
    """A straight segment (radius 0) or a circular arc of the boundary, in the body frame."""

    start: float                 # s at its start [m]
    length: float                # [m]
    origin: tuple[float, float]  # segment start point, or arc centre [m]
    angle: float                 # segment direction, or arc start angle [rad]
    radius: float                # 0 for a segment [m]


@dataclass(frozen=True)
class Boundary:
    """A closed convex boundary γ(s), s ∈ [0, length), counterclockwise, arc length."""

    shape: str
    length: float                # L [m]
    pieces: tuple[_Piece, ...]
    corners: tuple[float, ...]   # s of the points without a normal

    def evaluate(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(γ(s), n̂_in(s)) each s.shape + (2,) in the body frame; s taken modulo L."""
        s = np.mod(np.asarray(s, dtype=float), self.length)
        starts = np.array([p.start for p in self.pieces])
        k = np.clip(np.searchsorted(starts, s, side="right") - 1, 0, len(self.pieces) - 1)
        gamma = np.empty(s.shape + (2,))
        n_in = np.empty(s.shape + (2,))
        for i, p in enumerate(self.pieces):
            m = k == i
            u = s[m] - p.start
            if p.radius == 0.0:
                d = np.array([math.cos(p.angle), math.sin(p.angle)])
                gamma[m] = np.array(p.origin) + u[:, None] * d
                n_in[m] = np.array([-d[1], d[0]])           # (−γ'_y, γ'_x), Section 4.3
            else:
                a = p.angle + u / p.radius
                radial = np.stack([np.cos(a), np.sin(a)], axis=-1)
                gamma[m] = np.array(p.origin) + p.radius * radial
                n_in[m] = -radial
        return gamma, n_in


def _polygon_pieces(points: list[tuple[float, float]]) -> list[_Piece]:
    """The segments of a closed polygon through `points` (counterclockwise)."""
    pieces: list[_Piece] = []
    s = 0.0
    for i, (x0, y0) in enumerate(points):
        x1, y1 = points[(i + 1) % len(points)]
        length = math.hypot(x1 - x0, y1 - y0)
        if length > 0.0:
            pieces.append(_Piece(s, length, (x0, y0), math.atan2(y1 - y0, x1 - x0), 0.0))
            s += length
    return pieces


def boundary_of(shape: str, geometry: Any) -> Boundary:
    """The boundary of an object of `shape` ("ball", "dumbbell", "square") and `geometry` [m]."""
    if shape == "ball":
        r = float(geometry["diameter"]) / 2
        return Boundary("ball", 2 * math.pi * r, (_Piece(0.0, 2 * math.pi * r, (0.0, 0.0),
                                                         0.0, r),), ())
    if shape == "dumbbell":
        r = float(geometry["ball_diameter"]) / 2
        d = dumbbell_ball_offset(geometry)
        # bottom segment, right half circle, top segment, left half circle (counterclockwise)
        pieces = [_Piece(0.0, 2 * d, (-d, -r), 0.0, 0.0),
                  _Piece(2 * d, math.pi * r, (d, 0.0), -math.pi / 2, r),
                  _Piece(2 * d + math.pi * r, 2 * d, (d, r), math.pi, 0.0),
                  _Piece(4 * d + math.pi * r, math.pi * r, (-d, 0.0), math.pi / 2, r)]
        return Boundary("dumbbell", 4 * d + 2 * math.pi * r, tuple(pieces), ())
    if shape == "square":
        h = float(geometry["edge"]) / 2
        pieces = _polygon_pieces([(-h, -h), (h, -h), (h, h), (-h, h)])
        return Boundary("square", 8 * h, tuple(pieces), tuple(p.start for p in pieces))
    raise InputError(f"shape = {shape!r} must be one of 'ball', 'dumbbell', 'square'")


@dataclass(frozen=True)
class ContactSamples:
    """Contact candidates at t* for n sampled normal directions (world frame)."""

    angle: np.ndarray   # (n,) polar angle of n̂ in the body frame [rad]
    c: np.ndarray       # (n, 2) contact point [m]
    n: np.ndarray       # (n, 2) unit normal into the object
    r_o: np.ndarray     # (n, 2) c − o_o [m]


def support(boundary: Boundary, geometry: Any, angle: np.ndarray) -> np.ndarray:
    """Body-frame contact point (n, 2) [m] of a flat bat whose normal into the object has the
    body-frame polar angle `angle` (n,): the point of γ on the supporting line, where the
    outward direction u = −n̂ is extreme. On the smooth arcs it is γ(s) with n̂(s) = n̂; at the
    square's corners every n̂ of the corner's normal cone touches the corner (the bat's face
    is then the smooth body and gives the normal); flat pieces (one n̂ each) are measure zero."""
    u = -np.stack([np.cos(angle), np.sin(angle)], axis=-1)
    if boundary.shape == "ball":
        return float(geometry["diameter"]) / 2 * u
    if boundary.shape == "dumbbell":
        r = float(geometry["ball_diameter"]) / 2
        d = dumbbell_ball_offset(geometry)
        centre = np.stack([d * np.sign(u[:, 0]), np.zeros(u.shape[0])], axis=-1)
        return centre + r * u
    h = float(geometry["edge"]) / 2
    return h * np.sign(u)


def contact_samples(boundary: Boundary, geometry: Any, count: int, centre: np.ndarray,
                    theta: float, window: tuple[float, float] | None = None) -> ContactSamples:
    """`count` contacts at uniformly spaced body-frame normal angles, posed at centre (2,) [m]
    and rotation θ_o [rad].

    window: (start, width) [rad] of normal angle to sample (default all 2π); samples are
    cell midpoints.
    """
    start, width = (0.0, 2 * math.pi) if window is None else window
    angle = np.mod(start + (np.arange(count) + 0.5) * width / count, 2 * math.pi)
    gamma = support(boundary, geometry, angle)
    c, s_ = math.cos(theta), math.sin(theta)
    R = np.array([[c, -s_], [s_, c]])
    r_o = gamma @ R.T
    n_world = np.stack([np.cos(angle + theta), np.sin(angle + theta)], axis=-1)
    return ContactSamples(angle=angle, c=np.asarray(centre, float) + r_o, n=n_world, r_o=r_o)
