"""What perception knows of an object's look: its shape, sizes and markers (Fig. 4(a), Section 8).

`Appearance` carries the sizes the detector and the renderer share; `tape_rectangles` the "T"
of tapes on the square's face (this project's choice: the paper gives none); `bounding_radius`
the radius in Π that holds an object's image footprint. θ_o is the angle of the body x axis from
world x, counter-clockwise (world y up).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wambat.model.objects import dumbbell_ball_offset

__all__ = ["Appearance", "appearance", "bounding_radius", "tape_rectangles"]

# The "T" of tapes on the square's face, in units of the edge (body frame, x, y centres
# and half sizes): the bar across +x, the stem from it towards −x (for 0.07 m: bar
# 0.010 × 0.040 m at x = 0.025, stem 0.050 × 0.010 m at x = −0.005, 5 mm from the edges).
# A long stem and a short bar make the T's principal variances differ 5.3× (the detector's
# angle is the major axis: motion blur and noise turn it less the larger the difference).
_T_BAR = (0.357, 0.0, 0.0714, 0.286)    # centre x, centre y, half-width x, half-length y
_T_STEM = (-0.0714, 0.0, 0.357, 0.0714)


@dataclass(frozen=True)
class Appearance:
    """What the renderer and the detector know of an object's shape [m]."""

    shape: str                   # "ball" | "dumbbell" | "square"
    ball_radius: float = 0.0     # ball and dumbbell
    ball_offset: float = 0.0     # dumbbell: centre → each ball centre
    rod_radius: float = 0.0
    rod_half_length: float = 0.0
    edge: float = 0.0            # square
    thickness: float = 0.0


def appearance(name_or_config) -> Appearance:
    """The `Appearance` of an object name ("pingpong", ...) or an `ObjectConfig`."""
    cfg = name_or_config
    if isinstance(cfg, str):
        from wambat.config import load_object

        cfg = load_object(cfg)
    g = cfg.geometry
    if cfg.shape == "ball":
        return Appearance("ball", ball_radius=g["diameter"] / 2)
    if cfg.shape == "dumbbell":
        return Appearance("dumbbell", ball_radius=g["ball_diameter"] / 2,
                          ball_offset=dumbbell_ball_offset(g), rod_radius=g["rod_diameter"] / 2,
                          rod_half_length=g["rod_length"] / 2)
    return Appearance("square", edge=g["edge"], thickness=g["thickness"])


def tape_rectangles(edge: float) -> np.ndarray:
    """The T's two tapes: (2, 4) rows (centre x, centre y, half x, half y), body frame [m]."""
    return np.array([_T_BAR, _T_STEM]) * edge


def bounding_radius(app: Appearance) -> float:
    """Radius of a circle in Π about the centre that holds the object's image footprint [m]."""
    if app.shape == "ball":
        return app.ball_radius
    if app.shape == "dumbbell":
        return app.ball_offset + app.ball_radius
    return app.edge / math.sqrt(2) + app.thickness  # + parallax of the faces off Π
