"""Planar shapes of the bat and the objects (Fig. 4(a)), and their distance.

A shape is a union of convex pieces, each a disc (`Circle`) or a convex polygon with
counter-clockwise vertices (`Polygon`), in the body frame of its owner. `distance(A, B)`
is the smallest gap between two placed shapes with the closest points and the unit normal
from A to B; overlapping convex pieces give a negative gap (their penetration depth along
a vertex inside the other piece), which the contact search, stopping at first touch,
never reaches.

- ball: a disc of the ball's diameter;
- dumbbell: two discs (the balls, centres at ±d on the body x axis) and the rod, a
  rectangle of the rod's diameter between the ball centres;
- square: the square face, edge a;
- bat: the board between mount and tip, thickness 2 h (h = `Arm.face_offset`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wambat.config import ObjectConfig
from wambat.errors import InputError
from wambat.model.objects import dumbbell_ball_offset

__all__ = ["Circle", "Contact", "Polygon", "Shape", "distance", "object_shape", "place"]


@dataclass(frozen=True)
class Circle:
    center: np.ndarray   # (2,) [m]
    radius: float        # [m]


@dataclass(frozen=True)
class Polygon:
    vertices: np.ndarray  # (V, 2) counter-clockwise [m]


Shape = tuple[Circle | Polygon, ...]


@dataclass(frozen=True)
class Contact:
    """Closest approach of two shapes A, B."""

    gap: float            # [m], < 0 when they overlap
    point_a: np.ndarray   # (2,) on A [m]
    point_b: np.ndarray   # (2,) on B [m]
    normal: np.ndarray    # (2,) unit, from A towards B


def _rectangle(x0: float, x1: float, half: float) -> Polygon:
    return Polygon(np.array([[x0, -half], [x1, -half], [x1, half], [x0, half]]))


def object_shape(obj: ObjectConfig) -> Shape:
    """The true planar shape of a configured object in its body frame (see the docstring)."""
    g = obj.geometry
    if obj.shape == "ball":
        return (Circle(np.zeros(2), g["diameter"] / 2),)
    if obj.shape == "dumbbell":
        d, r = dumbbell_ball_offset(g), g["ball_diameter"] / 2
        return (Circle(np.array([d, 0.0]), r), Circle(np.array([-d, 0.0]), r),
                _rectangle(-d, d, g["rod_diameter"] / 2))
    if obj.shape == "square":
        a = g["edge"] / 2
        return (_rectangle(-a, a, a),)
    raise InputError(f"shape = {obj.shape!r} must be one of 'ball', 'dumbbell', 'square'")


def place(shape: Shape, position: np.ndarray, angle: float) -> Shape:
    """The shape rotated by `angle` [rad] and moved to `position` (2,) [m]."""
    c, s = np.cos(angle), np.sin(angle)
    R = np.array([[c, -s], [s, c]])
    out: list[Circle | Polygon] = []
    for piece in shape:
        if isinstance(piece, Circle):
            out.append(Circle(position + R @ piece.center, piece.radius))
        else:
            out.append(Polygon(piece.vertices @ R.T + position))
    return tuple(out)


def _closest_on_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    d = b - a
    u = np.clip(np.dot(p - a, d) / np.dot(d, d), 0.0, 1.0)
    return a + u * d


def _closest_on_polygon(p: np.ndarray, poly: Polygon) -> tuple[np.ndarray, bool]:
    """Closest boundary point of the polygon to p, and whether p lies inside."""
    V = poly.vertices
    best, best_d = V[0], np.inf
    inside = True
    for k in range(len(V)):
        a, b = V[k], V[(k + 1) % len(V)]
        e = b - a
        if e[0] * (p[1] - a[1]) - e[1] * (p[0] - a[0]) < 0.0:
            inside = False
        q = _closest_on_segment(p, a, b)
        dq = float(np.dot(p - q, p - q))
        if dq < best_d:
            best, best_d = q, dq
    return best, inside


def _unit(v: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    n = float(np.hypot(v[0], v[1]))
    return v / n if n > 1e-15 else fallback


def _circle_circle(a: Circle, b: Circle) -> Contact:
    n = _unit(b.center - a.center, np.array([1.0, 0.0]))
    gap = float(np.hypot(*(b.center - a.center))) - a.radius - b.radius
    return Contact(gap, a.center + a.radius * n, b.center - b.radius * n, n)


def _polygon_point(poly: Polygon, p: np.ndarray, radius: float) -> Contact:
    """Polygon A against a disc B (radius 0: a point)."""
    q, inside = _closest_on_polygon(p, poly)
    d = float(np.hypot(*(p - q)))
    n = _unit(p - q, np.array([1.0, 0.0]))
    if inside:
        n, d = -n, -d
    return Contact(d - radius, q, p - radius * n, n)


def _polygon_polygon(a: Polygon, b: Polygon) -> Contact:
    best: Contact | None = None
    for poly, other, flip in ((a, b, False), (b, a, True)):
        for p in other.vertices:
            c = _polygon_point(poly, p, 0.0)
            if flip:
                c = Contact(c.gap, c.point_b, c.point_a, -c.normal)
            if best is None or c.gap < best.gap:
                best = c
    assert best is not None  # separated convex polygons: a vertex against an edge is closest
    return best


def _pair(a: Circle | Polygon, b: Circle | Polygon) -> Contact:
    if isinstance(a, Circle) and isinstance(b, Circle):
        return _circle_circle(a, b)
    if isinstance(a, Polygon) and isinstance(b, Circle):
        return _polygon_point(a, b.center, b.radius)
    if isinstance(a, Circle) and isinstance(b, Polygon):
        c = _polygon_point(b, a.center, a.radius)
        return Contact(c.gap, c.point_b, c.point_a, -c.normal)
    assert isinstance(a, Polygon) and isinstance(b, Polygon)
    return _polygon_polygon(a, b)


def distance(a: Shape, b: Shape) -> Contact:
    """The closest pair of pieces of two placed shapes (smallest gap)."""
    best = None
    for pa in a:
        for pb in b:
            c = _pair(pa, pb)
            if best is None or c.gap < best.gap:
                best = c
    if best is None:
        raise InputError("distance() needs two non-empty shapes")
    return best
