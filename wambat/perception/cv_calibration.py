"""OpenCV camera calibration: the portable alternative to the grid of Appendix F (Section 9.2).

1. Several views of a planar chessboard (synthetic here: a board posed at random in
   front of the true camera, its corners projected with the true lens and perturbed by
   measurement noise) → `cv2.calibrateCamera`: intrinsics K and distortion
   (k1, k2, p1, p2, k3).
2. The pose of Π: `cv2.solvePnP` on the grid lying in Π (the 71 × 27 measured vertices
   of Appendix F with their known world coordinates, z = 0) with the estimated K and
   distortion; the result is a `Camera` whose `image_to_world` maps image points to Π
   (undistortPoints with tight criteria, then the ray meets z = 0).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from wambat.errors import WambatError
from wambat.perception.camera import Camera
from wambat.perception.grid_calibration import GridLayout
from wambat.validate import non_negative

__all__ = ["CvCalibration", "calibrate", "chessboard_views"]

BOARD_CORNERS = (12, 8)   # inner corners of the synthetic chessboard
BOARD_SQUARE = 0.08       # [m] its squares: a 0.96 × 0.64 m board
_EDGE_MARGIN = 5.0        # [px] corners must lie this far inside the image


@dataclass(frozen=True)
class CvCalibration:
    """An OpenCV calibration and its figures of merit."""

    camera: Camera            # estimated K, distortion and pose of Π
    rms_px: float             # reprojection RMS of calibrateCamera [px]
    n_views: int
    plane_rms_px: float       # reprojection RMS of the grid in Π after solvePnP [px]


def _random_rotation(rng: np.random.Generator, max_tilt: float) -> np.ndarray:
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    rvec = axis * rng.uniform(0.0, max_tilt)
    R, _ = cv2.Rodrigues(rvec)
    return R


def chessboard_views(camera: Camera, n_views: int = 25, noise_px: float = 0.1,
                     max_tilt: float = 0.7, rng: np.random.Generator | None = None):
    """Synthetic views: lists of board corners (n, 3) [m] and their image points (n, 2) [px].

    Each board faces the camera at 1.0-2.4 m, tilted by up to `max_tilt` [rad], centred
    on a random image point; views with a corner outside the image are drawn again.
    """
    non_negative("noise_px", noise_px)
    rng = rng if rng is not None else np.random.default_rng(0)
    nx, ny = BOARD_CORNERS
    gx, gy = np.meshgrid(np.arange(nx) - (nx - 1) / 2, np.arange(ny) - (ny - 1) / 2)
    board = np.stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)], axis=-1) * BOARD_SQUARE
    obj: list[np.ndarray] = []
    img: list[np.ndarray] = []
    while len(obj) < n_views:
        depth = rng.uniform(1.0, 2.4)
        target = rng.uniform([0.0, 0.0], [camera.width - 1, camera.height - 1])
        xn = camera.normalized(target)
        centre_cam = np.array([xn[0], xn[1], 1.0]) * depth
        R = _random_rotation(rng, max_tilt)
        pts_cam = board @ R.T + centre_cam
        if np.any(pts_cam[:, 2] < 0.3):
            continue
        uv, _ = cv2.projectPoints(pts_cam, np.zeros(3), np.zeros(3), camera.K, camera.dist)
        uv = uv.reshape(-1, 2)
        lo, hi = _EDGE_MARGIN, np.array([camera.width, camera.height]) - 1 - _EDGE_MARGIN
        if np.any(uv < lo) or np.any(uv > hi):
            continue
        obj.append(board.astype(np.float32))
        img.append((uv + rng.normal(0.0, noise_px, uv.shape)).astype(np.float32))
    return obj, img


def calibrate(true_camera: Camera, layout: GridLayout, plane_vertices_px: np.ndarray,
              n_views: int = 25, noise_px: float = 0.1,
              rng: np.random.Generator | None = None) -> CvCalibration:
    """Calibrate from synthetic chessboard views, then locate Π from its measured grid.

    plane_vertices_px: (27, 71, 2) measured image vertices of the grid in Π (as for
    `grid_calibration.fit_grid`), paired with `layout`'s world vertices.
    """
    rng = rng if rng is not None else np.random.default_rng(0)
    obj, img = chessboard_views(true_camera, n_views, noise_px, rng=rng)
    size = (true_camera.width, true_camera.height)
    rms, K, dist, _, _ = cv2.calibrateCamera(obj, img, size, None, None)
    rs, cs = layout.measured()
    world = layout.vertices()[rs, cs].reshape(-1, 2)
    world3 = np.concatenate([world, np.zeros((world.shape[0], 1))], axis=1)
    q = np.asarray(plane_vertices_px, float).reshape(-1, 2)
    ok, rvec, tvec = cv2.solvePnP(world3, q, K, dist, flags=cv2.SOLVEPNP_ITERATIVE)
    if not ok:
        raise WambatError("cv2.solvePnP failed to locate the work plane")
    rvec, tvec = cv2.solvePnPRefineLM(world3, q, K, dist, rvec, tvec)
    cam = Camera(K=K, dist=dist.reshape(-1)[:5], rvec=rvec.reshape(3), tvec=tvec.reshape(3),
                 width=true_camera.width, height=true_camera.height)
    plane_rms = float(np.sqrt(np.mean(np.sum((cam.project(world) - q) ** 2, axis=-1))))
    return CvCalibration(camera=cam, rms_px=float(rms), n_views=n_views, plane_rms_px=plane_rms)
