"""The high-speed camera viewing the work plane Π: OpenCV's pinhole model with distortion.

Section 8 of Jia, Gardner, Mu (IJRR 2019): one Ximea MQ022CG-CM camera (2048 × 1088
pixels of 5.5 µm, about 142 fps) with a Navitar NMV-6 6 mm wide-angle lens, about
2.2 m from Π, seeing a field of about 4 m. The paper does not model the lens (it maps
the image to Π with the grid of Appendix F); here the lens is OpenCV's model with
radial and tangential distortion (k1, k2, p1, p2, k3), whose values in
`config/camera.toml` are a synthetic stand-in for its strong barrel distortion.

World frame: x right, y up, z out of Π towards the camera [m]; Π is z = 0. The
camera looks straight at Π (optical axis along −z through `center`); its OpenCV
frame has x right, y down, z forward, so R_cw = diag(1, −1, −1). Image coordinates
(u, v) [px] have u to the right and v down, pixel centres at integers.

`Camera` also describes an estimated camera (from `cv_calibration`), whose pose may
be any rotation and translation.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from wambat.errors import InputError
from wambat.validate import finite_array, positive

__all__ = ["Camera", "PlanePoints", "UNDISTORT_CRITERIA", "default_camera"]

# cv2.undistortPoints iterates 5 times by default (1e-4 px at the corners); this reaches
# about 1e-10 px (OpenCV's default of 5 iterations leaves ~1e-4 px at the corners).
UNDISTORT_CRITERIA = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 20, 1e-9)


@dataclass(frozen=True)
class PlanePoints:
    """Image points mapped to a plane: world coordinates and where the mapping holds."""

    world: np.ndarray  # (..., 2) [m], NaN where not valid
    valid: np.ndarray  # (...,) bool: inside the image (or the calibrated region)


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class Camera:
    """A pinhole camera with OpenCV distortion and its pose relative to the world.

    K: (3, 3) intrinsic matrix [px]; dist: (5,) (k1, k2, p1, p2, k3); rvec, tvec:
    world → camera rotation (Rodrigues) and translation [m]; width, height [px].
    """

    K: np.ndarray
    dist: np.ndarray
    rvec: np.ndarray
    tvec: np.ndarray
    width: int
    height: int
    R: np.ndarray = field(init=False, repr=False)       # world → camera rotation
    origin: np.ndarray = field(init=False, repr=False)  # camera centre in the world [m]

    def __post_init__(self) -> None:
        K = finite_array("K", self.K, (3, 3))
        if K.shape != (3, 3) or K[0, 0] <= 0 or K[1, 1] <= 0:
            raise InputError(f"K = {K} must be a 3 × 3 intrinsic matrix with focal lengths > 0")
        positive("width", self.width)
        positive("height", self.height)
        object.__setattr__(self, "K", _readonly(K))
        object.__setattr__(self, "dist", _readonly(finite_array("dist", self.dist).reshape(-1)))
        object.__setattr__(self, "rvec", _readonly(finite_array("rvec", self.rvec).reshape(3)))
        object.__setattr__(self, "tvec", _readonly(finite_array("tvec", self.tvec).reshape(3)))
        R, _ = cv2.Rodrigues(self.rvec)
        object.__setattr__(self, "R", _readonly(R))
        object.__setattr__(self, "origin", _readonly(-R.T @ self.tvec))

    @classmethod
    def from_config(cls, cfg=None) -> Camera:
        """The design camera of `config/camera.toml` (a `CameraConfig`; loaded if None)."""
        if cfg is None:
            from wambat.config import load_camera

            cfg = load_camera()
        f_px = cfg.focal_length / cfg.pixel_size  # focal length in pixels
        K = np.array([[f_px, 0.0, (cfg.width - 1) / 2],
                      [0.0, f_px, (cfg.height - 1) / 2],
                      [0.0, 0.0, 1.0]])
        R = np.diag([1.0, -1.0, -1.0])                        # looks along −z of the world
        c = np.array([cfg.center[0], cfg.center[1], cfg.distance])  # camera centre [m]
        rvec, _ = cv2.Rodrigues(R)
        return cls(K=K, dist=np.asarray(cfg.distortion, float), rvec=rvec.reshape(3),
                   tvec=-R @ c, width=int(cfg.width), height=int(cfg.height))

    # ------------------------------------------------------------------ world → image
    def project(self, points: np.ndarray) -> np.ndarray:
        """Image points [px] (..., 2) of world points (..., 2) on Π or (..., 3) in space."""
        p = finite_array("points", points)
        if p.ndim == 0 or p.shape[-1] not in (2, 3):
            raise InputError(f"points has shape {p.shape}, expected trailing 2 or 3")
        if p.shape[-1] == 2:
            p = np.concatenate([p, np.zeros(p.shape[:-1] + (1,))], axis=-1)
        flat = np.ascontiguousarray(p.reshape(-1, 3))
        if flat.shape[0] == 0:
            return np.zeros(p.shape[:-1] + (2,))
        uv, _ = cv2.projectPoints(flat, self.rvec, self.tvec, self.K, self.dist)
        return uv.reshape(p.shape[:-1] + (2,))

    # ------------------------------------------------------------------ image → world
    def normalized(self, pixels: np.ndarray) -> np.ndarray:
        """Undistorted normalized coordinates (x/z, y/z) (..., 2) of image points [px]."""
        q = np.asarray(pixels, dtype=float)
        flat = np.ascontiguousarray(q.reshape(-1, 1, 2))
        if flat.shape[0] == 0:
            return np.zeros(q.shape)
        xn = cv2.undistortPoints(flat, self.K, self.dist, criteria=UNDISTORT_CRITERIA)
        return xn.reshape(q.shape)

    def rays(self, pixels: np.ndarray) -> np.ndarray:
        """World directions (..., 3) of the rays through image points [px] (not unit)."""
        xn = self.normalized(pixels)
        d_cam = np.concatenate([xn, np.ones(xn.shape[:-1] + (1,))], axis=-1)
        return d_cam @ self.R  # R^T d for each row vector

    def in_image(self, pixels: np.ndarray) -> np.ndarray:
        """Mask (...,) of image points inside the sensor (pixel edges at −0.5, size − 0.5)."""
        q = np.asarray(pixels, dtype=float)
        return ((q[..., 0] >= -0.5) & (q[..., 0] <= self.width - 0.5)
                & (q[..., 1] >= -0.5) & (q[..., 1] <= self.height - 0.5))

    def image_to_world(self, pixels: np.ndarray, z: float = 0.0) -> PlanePoints:
        """World (x, y) [m] where the rays through image points (..., 2) [px] meet the plane z.

        z = 0 is Π; z = h gives points on a face at height h (the square's tapes).
        Points outside the image are mapped but flagged not valid; NaN raises InputError.
        """
        q = finite_array("pixels", pixels, (2,))
        d = self.rays(q)
        o = self.origin
        s = (z - o[2]) / d[..., 2]                       # ray parameter at the plane
        world = o[:2] + s[..., None] * d[..., :2]
        valid = self.in_image(q) & (s > 0)
        return PlanePoints(world=np.where(valid[..., None], world, np.nan), valid=valid)

    def jacobian_to_world(self, pixels: np.ndarray, z: float = 0.0,
                          step: float = 0.5) -> np.ndarray:
        """∂(world x, y)/∂(u, v) (..., 2, 2) [m/px] by central differences of `image_to_world`."""
        q = finite_array("pixels", pixels, (2,))
        cols = []
        for k in range(2):
            e = np.zeros(2)
            e[k] = step
            plus = self._to_plane_raw(q + e, z)
            minus = self._to_plane_raw(q - e, z)
            cols.append((plus - minus) / (2 * step))
        return np.stack(cols, axis=-1)

    def _to_plane_raw(self, q: np.ndarray, z: float) -> np.ndarray:
        d = self.rays(q)
        s = (z - self.origin[2]) / d[..., 2]
        return self.origin[:2] + s[..., None] * d[..., :2]

    def metres_per_pixel(self) -> float:
        """Scale on Π at the image centre [m/px] (distance / focal length in pixels)."""
        centre = np.array([(self.width - 1) / 2, (self.height - 1) / 2])
        J = self.jacobian_to_world(centre)
        return float(np.sqrt(abs(np.linalg.det(J))))


def default_camera() -> Camera:
    """The camera of `config/camera.toml`."""
    return Camera.from_config()
