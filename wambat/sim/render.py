"""Synthetic camera frames of the three objects of Fig. 4(a), for the simulator and tests.

Each object is ray-cast in 3D as the camera sees it: every pixel is supersampled
(s × s rays through sub-pixel points, each undistorted with the camera model, so the
lens distortion and the perspective are exact), and the object is moved over the
exposure (time samples around the pose, which is the pose at mid-exposure) for motion
blur. Averaging the samples anti-aliases the edges, so sub-pixel centroids mean
something. Gaussian sensor noise is added last; images are BGR uint8.

Objects (Fig. 4(a), Section 8), centred on Π (z = 0), rotated by θ_o about z:
- ball: a white sphere (diameter 0.04);
- dumbbell: two balls joined by a tube (visible length rod_length, diameter
  rod_diameter); the ball on the body +x axis is orange, the orientation marker;
- square: a cork box (edge × edge × thickness) with two blue tapes in a "T" on its
  face towards the camera: the stem along body +x, the bar across it near the +x edge.
  The tape sizes and colours are this project's choice (the paper gives none).

θ_o is the angle of the body x axis from world x, counter-clockwise (world y up).
Shading is flat (every face of an object has the same brightness), a stand-in for the
diffuse lighting of the experiments.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wambat.perception.appearance import Appearance, bounding_radius, tape_rectangles
from wambat.validate import finite, finite_array, non_negative

__all__ = ["BACKGROUND", "COLOURS", "Frame", "Pose", "object_window", "render_frame"]

BACKGROUND = (38.0, 36.0, 34.0)  # BGR of the dark backdrop
COLOURS = {                      # BGR, equal value (max channel) within an object
    "white": (235.0, 235.0, 235.0),
    "orange": (40.0, 130.0, 235.0),
    "tube": (235.0, 228.0, 220.0),
    "cork": (95.0, 140.0, 190.0),
    "tape": (190.0, 110.0, 50.0),
}
_MIN_DIR = 1e-12                         # guards slab tests against zero direction components


@dataclass(frozen=True)
class Pose:
    """An object's true pose at mid-exposure and its velocity (for motion blur)."""

    position: tuple[float, float]                  # (x, y) in Π [m]
    angle: float = 0.0                             # θ_o [rad]
    velocity: tuple[float, float] = (0.0, 0.0)     # [m/s]
    angular_velocity: float = 0.0                  # ω_o [rad/s]

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", tuple(finite_array("position", self.position, (2,))))
        object.__setattr__(self, "velocity", tuple(finite_array("velocity", self.velocity, (2,))))
        finite("angle", self.angle)
        finite("angular_velocity", self.angular_velocity)


@dataclass(frozen=True)
class Frame:
    """A rendered image (or a window of one) and where it sits in the full image."""

    image: np.ndarray              # (h, w, 3) BGR uint8
    origin: tuple[int, int]        # (u0, v0) [px] of image[0, 0] in the full frame


def object_window(camera, app: Appearance, pose: Pose, exposure: float = 0.0,
                  margin: int = 3) -> tuple[int, int, int, int]:
    """(u0, v0, w, h) [px] of the image region the object can touch during the exposure."""
    rb = bounding_radius(app)
    phi = np.linspace(0.0, 2 * np.pi, 24, endpoint=False)
    ring = rb * np.stack([np.cos(phi), np.sin(phi)], axis=-1)
    v = np.asarray(pose.velocity)
    centres = np.asarray(pose.position) + np.outer([-0.5, 0.5], v * exposure)   # (2, 2)
    uv = camera.project((centres[:, None, :] + ring[None]).reshape(-1, 2))
    lo = np.floor(uv.min(axis=0)).astype(int) - margin
    hi = np.ceil(uv.max(axis=0)).astype(int) + margin
    lo = np.maximum(lo, 0)
    hi = np.minimum(hi, [camera.width - 1, camera.height - 1])
    return int(lo[0]), int(lo[1]), int(max(hi[0] - lo[0] + 1, 0)), int(max(hi[1] - lo[1] + 1, 0))


# --------------------------------------------------------------------------- ray casting
def _sphere_t(o: np.ndarray, d: np.ndarray, c: np.ndarray, r: float) -> np.ndarray:
    """First ray parameter where rays o + t d (unit d) meet a sphere; inf if they miss."""
    oc = o - c
    b = np.einsum("...i,...i->...", oc, d)
    disc = b * b - (np.einsum("...i,...i->...", oc, oc) - r * r)
    t = -b - np.sqrt(np.maximum(disc, 0.0))
    return np.where(disc > 0.0, t, np.inf)


def _tube_t(o: np.ndarray, d: np.ndarray, rho: float, half: float) -> np.ndarray:
    """First hit of the tube along body x (|x| ≤ half, radius rho); inf if none."""
    a = d[..., 1] ** 2 + d[..., 2] ** 2
    b = o[..., 1] * d[..., 1] + o[..., 2] * d[..., 2]
    c = o[..., 1] ** 2 + o[..., 2] ** 2 - rho * rho
    disc = b * b - a * c
    t = (-b - np.sqrt(np.maximum(disc, 0.0))) / np.maximum(a, _MIN_DIR)
    x = o[..., 0] + t * d[..., 0]
    return np.where((disc > 0.0) & (np.abs(x) <= half), t, np.inf)


def _in_rects(x: np.ndarray, y: np.ndarray, rects: np.ndarray) -> np.ndarray:
    inside = np.zeros(x.shape, bool)
    for cx, cy, hx, hy in rects:
        inside |= (np.abs(x - cx) <= hx) & (np.abs(y - cy) <= hy)
    return inside


def _cast(app: Appearance, o: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Hit mask (...,) and BGR colour (..., 3) of rays in the object's body frame."""
    col = np.zeros(d.shape[:-1] + (3,))
    if app.shape == "ball":
        hit = np.isfinite(_sphere_t(o, d, np.zeros(3), app.ball_radius))
        col[hit] = COLOURS["white"]
        return hit, col
    if app.shape == "dumbbell":
        off = np.array([app.ball_offset, 0.0, 0.0])
        t = np.stack([_sphere_t(o, d, off, app.ball_radius),       # orange marker, body +x
                      _sphere_t(o, d, -off, app.ball_radius),
                      _tube_t(o, d, app.rod_radius, app.rod_half_length)], axis=-1)
        first = np.argmin(t, axis=-1)
        hit = np.isfinite(np.min(t, axis=-1))
        palette = np.array([COLOURS["orange"], COLOURS["white"], COLOURS["tube"]])
        col[hit] = palette[first[hit]]
        return hit, col
    # square: slab test of the box |x|, |y| ≤ a/2, |z| ≤ h/2
    half = np.array([app.edge / 2, app.edge / 2, app.thickness / 2])
    dd = np.where(np.abs(d) < _MIN_DIR, _MIN_DIR, d)
    t1, t2 = (-half - o) / dd, (half - o) / dd
    t_near = np.minimum(t1, t2)
    t_in, face = t_near.max(axis=-1), t_near.argmax(axis=-1)
    t_out = np.maximum(t1, t2).min(axis=-1)
    hit = (t_in < t_out) & (t_out > 0.0)
    p = o + t_in[..., None] * d
    on_tape = hit & (face == 2) & (p[..., 2] > 0) & _in_rects(p[..., 0], p[..., 1],
                                                              tape_rectangles(app.edge))
    col[hit] = COLOURS["cork"]
    col[on_tape] = COLOURS["tape"]
    return hit, col


def render_frame(camera, app: Appearance, pose: Pose, *,
                 window: tuple[int, int, int, int] | None = None,
                 exposure: float = 0.0, noise_sigma: float = 2.0, supersample: int = 4,
                 blur_step_px: float = 0.5, rng: np.random.Generator | None = None) -> Frame:
    """Render the object at `pose` as the camera sees it.

    window: (u0, v0, w, h) [px] of the full frame to render (None: the full frame);
    exposure: [s] shutter time for motion blur (0: none); noise_sigma: Gaussian sensor
    noise [DN]; supersample: s for s × s rays per pixel; blur_step_px: the object moves
    at most about this far between time samples [px].
    """
    non_negative("exposure", exposure)
    non_negative("noise_sigma", noise_sigma)
    rng = rng if rng is not None else np.random.default_rng(0)
    u0, v0, w, h = window if window is not None else (0, 0, camera.width, camera.height)
    img = np.empty((h, w, 3))
    img[:] = BACKGROUND
    bu0, bv0, bw, bh = object_window(camera, app, pose, exposure)
    a0, b0 = max(bu0, u0), max(bv0, v0)
    a1, b1 = min(bu0 + bw, u0 + w), min(bv0 + bh, v0 + h)
    if a1 > a0 and b1 > b0:
        img[b0 - v0:b1 - v0, a0 - u0:a1 - u0] = _render_box(
            camera, app, pose, (a0, b0, a1 - a0, b1 - b0), exposure, supersample, blur_step_px)
    if noise_sigma > 0:
        img += rng.normal(0.0, noise_sigma, img.shape)
    return Frame(image=np.clip(np.rint(img), 0, 255).astype(np.uint8), origin=(u0, v0))


def _render_box(camera, app, pose, box, exposure, s, blur_step_px) -> np.ndarray:
    u0, v0, w, h = box
    sub = (np.arange(s) + 0.5) / s - 0.5                                # sub-pixel offsets
    uu = (u0 + np.arange(w))[:, None] + sub[None, :]                    # (w, s)
    vv = (v0 + np.arange(h))[:, None] + sub[None, :]                    # (h, s)
    U = np.broadcast_to(uu.reshape(1, 1, w, s), (h, s, w, s))
    V = np.broadcast_to(vv.reshape(h, s, 1, 1), (h, s, w, s))
    d = camera.rays(np.stack([U, V], axis=-1).reshape(-1, 2))           # (n, 3)
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    vel = np.asarray(pose.velocity)
    m_per_px = camera.metres_per_pixel()
    travel_px = (np.hypot(*vel) * exposure
                 + abs(pose.angular_velocity) * exposure * bounding_radius(app)) / m_per_px
    n_t = max(1, math.ceil(travel_px / blur_step_px))
    taus = ((np.arange(n_t) + 0.5) / n_t - 0.5) * exposure
    acc = np.zeros((d.shape[0], 3))
    for tau in taus:
        centre = np.array([*(np.asarray(pose.position) + vel * tau), 0.0])
        th = pose.angle + pose.angular_velocity * tau
        c, sn = math.cos(th), math.sin(th)
        Rt = np.array([[c, sn, 0.0], [-sn, c, 0.0], [0.0, 0.0, 1.0]])   # world → body
        o = Rt @ (camera.origin - centre)
        hit, col = _cast(app, np.broadcast_to(o, d.shape), d @ Rt.T)
        col[~hit] = BACKGROUND
        acc += col
    acc /= n_t
    return acc.reshape(h, s, w, s, 3).mean(axis=(1, 3))
