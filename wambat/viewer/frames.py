"""Where the work plane Π sits in the URDF's world, and the camera that looks at it.

Π's embedding is measured from the arm model (`Arm.derived`: origin on the J1 axis, x along
the paper's x, y up against gravity, the normal along J1; Section 4.1, Fig. 7). The browser
view looks at Π head-on through an orthographic camera on the normal's side, so that a point
(x, y) of Π lands at a pixel that `OrthoView.pixel` computes: the browser test checks the
drawing there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wambat.validate import finite_array, positive

__all__ = ["OrthoView", "PlaneFrame", "plane_frame", "pose_matrix"]


@dataclass(frozen=True)
class PlaneFrame:
    """Π in world coordinates: origin (3,) [m] and unit axes x, y, normal (3,)."""

    origin: np.ndarray
    x_axis: np.ndarray
    y_axis: np.ndarray
    normal: np.ndarray

    def to_world(self, p: np.ndarray, depth: np.ndarray | float = 0.0) -> np.ndarray:
        """World points (..., 3) [m] of Π's points p (..., 2), `depth` [m] along the normal."""
        p = finite_array("p", p, (2,))
        d = np.asarray(depth, dtype=float)[..., None]
        return (self.origin + p[..., :1] * self.x_axis + p[..., 1:] * self.y_axis
                + d * self.normal)

    def rotation(self) -> np.ndarray:
        """(3, 3) world rotation whose columns are Π's x, y and normal."""
        return np.stack([self.x_axis, self.y_axis, self.normal], axis=-1)


def plane_frame(arm) -> PlaneFrame:
    """Π's embedding measured from the arm model (`wambat.model.arm.Arm`)."""
    d = arm.derived
    return PlaneFrame(*(np.array(v, dtype=float) for v in
                        (d.origin, d.x_axis, d.y_axis, d.normal_axis)))


def pose_matrix(frame: PlaneFrame, p: np.ndarray, angle: float, depth: float = 0.0) -> np.ndarray:
    """(4, 4) world transform of a body at p (2,) [m] in Π turned by `angle` [rad] about Π's
    normal (counter-clockwise in Π: body x at `angle` from Π's x)."""
    c, s = np.cos(angle), np.sin(angle)
    body = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    out = np.eye(4)
    out[:3, :3] = frame.rotation() @ body
    out[:3, 3] = frame.to_world(np.asarray(p, dtype=float), depth)
    return out


@dataclass(frozen=True)
class OrthoView:
    """An orthographic camera facing Π from its normal side.

    centre (2,) [m]: the point of Π at the image centre; height [m]: the height of Π that
    fills the image; width_px, height_px: the image size (the browser's viewport);
    distance [m]: how far along the normal the camera stands.
    """

    centre: tuple[float, float]
    height: float
    width_px: int = 1280
    height_px: int = 720
    distance: float = 6.0

    def __post_init__(self) -> None:
        finite_array("centre", self.centre, (2,), exact=True)
        positive("height", self.height)
        positive("width_px", self.width_px)
        positive("height_px", self.height_px)
        positive("distance", self.distance)

    @property
    def width(self) -> float:
        """Width of Π [m] that fills the image."""
        return self.height * self.width_px / self.height_px

    def pixel(self, p: np.ndarray) -> np.ndarray:
        """Pixel (column, row) (..., 2) of Π's points p (..., 2) [m] (row 0 at the top)."""
        p = finite_array("p", p, (2,))
        scale = self.height_px / self.height                     # [px / m]
        col = self.width_px / 2 + (p[..., 0] - self.centre[0]) * scale
        row = self.height_px / 2 - (p[..., 1] - self.centre[1]) * scale
        return np.stack([col, row], axis=-1)
