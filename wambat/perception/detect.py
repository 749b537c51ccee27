"""Detection of the flying object in a camera frame: sub-pixel centroid and orientation.

Section 8 of Jia, Gardner, Mu (IJRR 2019): the position is that of the object's centre;
the dumbbell's orientation is the vector from its centre to the orange ball; the cork
square's comes from its two tapes in a "T".

Method, in a window of the frame (a tracking window, or the box found by a decimated
full-frame search):
1. brightness V = max(B, G, R); the backdrop level is the median V of the window's
   border, the object level the median V inside the silhouette, the largest external
   contour above half-way between the two;
2. the silhouette's centroid is the first moment of the coverage
   c = clip((V − backdrop)/(object − backdrop), 0, 1) over the silhouette dilated by a few
   pixels. The renderer gives every face of an object the same V, so c is the
   anti-aliased area coverage and the centroid is sub-pixel (for a motion-blurred image,
   the mid-exposure centroid);
3. what is measured: the silhouette's centroid is not the image of the centre. For the
   dumbbell and square the detector returns the area centroid in Π (`plane_centroid`:
   second order in the object's extent, which removes the lens curvature's bias); for
   the ball it subtracts the predicted offset of the sphere's perspective silhouette
   (`ball_silhouette_offset`). `centroid` keeps the raw measurement, `center` is the
   image of the centre, `position` the centre in Π;
4. orientation (in Π, counter-clockwise from world x): dumbbell — the centroid of the
   orange weight max(R − B, 0) mapped to Π, minus the centre; square — each pixel's
   (B, R) unmixed into cork, tape and backdrop, the tape fraction's moments carried to the
   tapes' plane z = thickness/2 to third order (`plane_covariance`), its major principal
   axis (the T's stem), signed by the side of the T's centroid (the bar end). Motion blur
   convolves the image with a segment, which adds its covariance (L²/12 along the motion)
   to the tapes' moments and turns that axis by about L²/12 · sin 2φ / (2 Δλ), Δλ the
   difference of the T's principal variances: the T of `appearance.tape_rectangles` makes Δλ
   large (the stem's variance is 5.3× the bar's) so that 8 mm of blur turns it ≤ 0.55°. The
   square's silhouette coverage is its unmixed 1 − backdrop fraction (V dips where cork and
   tape mix within a pixel, which biased the centroid).
No detection is a result (`found=False` with a reason), never an exception.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import cv2
import numpy as np

from wambat.perception.appearance import Appearance
from wambat.perception.plane_moments import (
    _plane_derivatives,
    _PlaneDerivatives,
    ball_silhouette_offset,
    plane_centroid,
    plane_covariance,
)

if TYPE_CHECKING:
    from wambat.perception.camera import Camera

__all__ = ["DetectorSettings", "Detection", "ball_silhouette_offset", "detect",
           "detect_full_frame", "detect_in_window", "plane_centroid", "plane_covariance"]

_NAN2 = (math.nan, math.nan)
# m3[i, j, k] = E[d_i d_j d_k] (0: u, 1: v) depends only on how many indices are v
_M3_NV = np.indices((2, 2, 2)).sum(axis=0)
_MIN_UNMIX_DET = 1.0  # [DN²] cork, tape and backdrop colours must span the (B, R) plane


@dataclass(frozen=True)
class DetectorSettings:
    """Thresholds of the detector."""

    min_contrast: float = 40.0   # object − backdrop brightness needed to see anything [DN]
    min_area: float = 12.0       # [px] smallest silhouette
    dilate_px: int = 3           # margin around the silhouette for the moments [px]
    marker_min: float = 20.0     # smallest colour difference counted as marker [DN]
    coarse_step: int = 4         # decimation of the full-frame search [px]
    correct_ball_offset: bool = True


@dataclass(frozen=True)
class Detection:
    """One frame's measurement; `found=False` carries the reason and NaN values."""

    found: bool
    reason: str
    centroid: tuple[float, float] = _NAN2  # silhouette centroid (u, v) [px]
    center: tuple[float, float] = _NAN2    # image of the object's centre (u, v) [px]
    position: tuple[float, float] = _NAN2  # centre in Π (x, y) [m]
    angle: float = math.nan                # θ_o [rad] in (−π, π]; NaN for the ball
    area: float = 0.0                      # silhouette area (sum of coverage) [px²]
    window: tuple[int, int, int, int] = (0, 0, 0, 0)  # (u0, v0, w, h) searched [px]


def _missed(reason: str, window: Sequence[int]) -> Detection:
    u0, v0, w, h = (int(x) for x in window)
    return Detection(found=False, reason=reason, window=(u0, v0, w, h))


def _median(a: np.ndarray) -> float:
    """Median (upper one for even sizes) of a 1-D array, without np.median's overhead."""
    k = a.size // 2
    return float(np.partition(a, k)[k])


def _value(img: np.ndarray) -> np.ndarray:
    """max(B, G, R) as float32 (elementwise: NumPy's reduce over a length-3 axis is slow)."""
    return np.maximum(np.maximum(img[..., 0], img[..., 1]), img[..., 2]).astype(np.float32)


def detect_in_window(image: np.ndarray, camera: Camera, app: Appearance,
                     window: tuple[int, int, int, int], origin: tuple[int, int] = (0, 0),
                     settings: DetectorSettings = DetectorSettings()) -> Detection:
    """Detect the object inside `window` = (u0, v0, w, h) [px, full-frame coordinates].

    image: BGR uint8, the full frame or a part of it whose pixel [0, 0] is at `origin`.
    """
    H, W = image.shape[:2]
    ou, ov = (int(x) for x in origin)
    u0, v0, w, h = (int(x) for x in window)
    u0, v0 = max(u0, ou), max(v0, ov)
    w, h = min(w, ou + W - u0), min(h, ov + H - v0)
    win = (u0, v0, w, h)
    if w < 3 or h < 3:
        return _missed("window lies outside the image", win)
    roi = image[v0 - ov:v0 - ov + h, u0 - ou:u0 - ou + w]
    V = _value(roi)
    border = np.concatenate([V[0], V[-1], V[1:-1, 0], V[1:-1, -1]])
    bg = _median(border)
    peak = float(V.max())
    if peak - bg < settings.min_contrast:
        return _missed(f"no object: contrast {peak - bg:.0f} < {settings.min_contrast:.0f} DN", win)
    found = _silhouette(V, bg, peak, win, camera, settings)
    if isinstance(found, str):
        return _missed(found, win)
    x, y, comp = found
    m = settings.dilate_px
    sl = np.s_[y - m:y - m + comp.shape[0], x - m:x - m + comp.shape[1]]
    inside = comp > 0
    region = cv2.dilate(comp, _disc(m)) > 0
    Vs = V[sl]
    level = _median(Vs[inside])
    c = np.clip((Vs - bg) / max(level - bg, 1.0), 0.0, 1.0) * region
    offset = (u0 + x - m, v0 + y - m)                       # full-frame (u, v) of patch [0, 0]
    if app.shape == "ball":
        mass, centroid, cov = _weighted_moments(c, offset)
        return _ball(camera, app, centroid, mass, win, settings)
    patch = roi[sl].astype(np.float64)
    if app.shape == "dumbbell":
        marker = _orange_marker(patch, region, offset, settings)
        z_marker = 0.0                                      # the orange ball is centred on Π
    else:
        rim = np.concatenate([roi[0], roi[-1], roi[1:-1, 0], roi[1:-1, -1]])
        backdrop = (_median(rim[:, 0].astype(float)), _median(rim[:, 2].astype(float)))
        marker = _tape_marker(patch, Vs, inside, level, backdrop, offset, settings)
        z_marker = app.thickness / 2                        # the tapes lie on the front face
        if marker is not None:  # V = max(B, G, R) dips where cork and tape mix: unmixed coverage
            c = marker[3] * region
            marker = marker[:3]
    mass, centroid, cov = _weighted_moments(c, offset)
    if marker is None:
        world = plane_centroid(camera, centroid, cov)
        return Detection(found=False, reason="orientation marker not found",
                         centroid=tuple(centroid), center=tuple(camera.project(world)),
                         position=tuple(world), area=mass, window=win)
    mu_m, cov_m, m3_m = marker
    d = _plane_derivatives(camera, np.stack([centroid, mu_m]), np.array([0.0, z_marker]))
    world = plane_centroid(camera, centroid, cov, deriv=d)
    center = camera.project(world)
    if not bool(camera.in_image(center)):
        return _missed("object centre maps outside the image", win)
    if app.shape == "dumbbell":
        direction = d.X[1] - world                          # centre → orange ball
    else:
        one = _PlaneDerivatives(X=d.X[1:], J=d.J[1:], H=d.H[1:], g=d.g[1:])
        to_bar = d.X[1] - world
        direction = _stem_direction(plane_covariance(camera, mu_m, cov_m, m3_m, deriv=one), to_bar)
    angle = math.atan2(direction[1], direction[0])
    return Detection(found=True, reason="ok", centroid=tuple(centroid), center=tuple(center),
                     position=tuple(world), angle=angle, area=mass, window=win)


def _stem_direction(tape_cov: np.ndarray, to_marker: np.ndarray) -> np.ndarray:
    """Unit major axis (2,) of the tapes' covariance (the T's stem), pointing to the bar end."""
    _, evecs = np.linalg.eigh(tape_cov)
    direction = evecs[:, 1]
    return -direction if np.dot(direction, to_marker) < 0 else direction


def _silhouette(V, bg, peak, win, camera, settings):
    """(x, y, mask) of the largest blob above half-way, padded by `dilate_px`; or a reason."""
    u0, v0, w, h = win
    mask = (V > bg + 0.5 * (peak - bg)).astype(np.uint8)
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    best = max(contours, key=cv2.contourArea)               # the largest blob is the object
    x, y, bw, bh = cv2.boundingRect(best)
    m = settings.dilate_px
    if x < m or y < m or x + bw > w - m or y + bh > h - m:
        at_image_edge = ((x < m and u0 == 0) or (y < m and v0 == 0)
                         or (x + bw > w - m and u0 + w >= camera.width)
                         or (y + bh > h - m and v0 + h >= camera.height))
        return f"object touches the {'image' if at_image_edge else 'window'} border"
    comp = np.zeros((bh + 2 * m, bw + 2 * m), np.uint8)
    cv2.drawContours(comp, [best], -1, 1, thickness=cv2.FILLED, offset=(m - x, m - y))
    comp &= mask[y - m:y + bh + m, x - m:x + bw + m]
    area = int(np.count_nonzero(comp))
    if area < settings.min_area:
        return f"object too small: {area} px < {settings.min_area:.0f} px"
    return x, y, comp


@functools.lru_cache(maxsize=8)
def _disc(radius: int) -> np.ndarray:
    """Disc-shaped structuring element of the given radius [px] (cached constant)."""
    return cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1, 2 * radius + 1))


def _ball(camera, app, centroid, mass, win, settings) -> Detection:
    center = centroid
    if settings.correct_ball_offset:
        w0 = camera.image_to_world(centroid).world
        center = centroid - ball_silhouette_offset(camera, app.ball_radius, w0)
    pos = camera.image_to_world(center)
    if not bool(pos.valid):
        return _missed("object centre maps outside the image", win)
    return Detection(found=True, reason="ok", centroid=tuple(centroid), center=tuple(center),
                     position=tuple(pos.world), area=mass, window=win)


def _orange_marker(patch, region, offset, settings):
    """Centroid of the orange weight max(R − B, 0) (white, tube and backdrop have R ≈ B)."""
    diff = patch[..., 2] - patch[..., 0]
    wgt = np.where(region & (diff > settings.marker_min), diff, 0.0)
    s, mu, cov = _weighted_moments(wgt, offset)
    return None if s <= 0.0 else (mu, cov, None)


def _tape_marker(patch, V, inside, level, backdrop_br, offset, settings):
    """Centroid, covariance and third moments [px, px², px³] of the tapes' coverage, and the
    square's coverage (1 − backdrop fraction, clipped to [0, 1]) per pixel; or None.

    Each pixel's colour (B, R) is unmixed linearly into cork, tape and backdrop (their
    fractions sum to one), so partial pixels count by their tape fraction at the tapes'
    edges and at the square's border alike; the endmembers are the medians of the clearly
    cork and clearly tape pixels and the window border. Noise on the fraction is about
    0.015 per pixel at 2 DN; only pixels within 2 px of the tapes are summed.
    """
    B, R = patch[..., 0], patch[..., 2]
    diff = B - R                                              # tape > 0 > cork
    bright = inside & (V > 0.9 * level)
    cork_sel = bright & (diff < -settings.marker_min)
    tape_sel = bright & (diff > settings.marker_min)
    if not tape_sel.any() or not cork_sel.any():
        return None
    M = np.array([[_median(B[cork_sel]), _median(B[tape_sel]), backdrop_br[0]],
                  [_median(R[cork_sel]), _median(R[tape_sel]), backdrop_br[1]],
                  [1.0, 1.0, 1.0]])                           # columns: cork, tape, backdrop
    if abs(np.linalg.det(M)) < _MIN_UNMIX_DET:
        return None
    Mi = np.linalg.inv(M)
    row = Mi[1]                                               # tape fraction from (B, R, 1)
    frac = row[0] * B + row[1] * R + row[2]
    near = cv2.dilate((inside & (frac > 0.5)).astype(np.uint8), _disc(2)) > 0
    wgt = np.where(near, frac, 0.0)
    s, mu, cov, m3 = _weighted_moments(wgt, offset, third=True)
    coverage = np.clip(1.0 - (Mi[2, 0] * B + Mi[2, 1] * R + Mi[2, 2]), 0.0, 1.0)
    return None if s <= 0.0 else (mu, cov, m3, coverage)


def _weighted_moments(wgt: np.ndarray, offset, third: bool = False):
    """Mass, centroid (+ offset) [px], covariance [px²] (and third moments (2, 2, 2) [px³]).

    All central moments E[dv^p du^q] up to order 3 come from one product Pvᵀ W Pu of the
    weight image with the powers of the pixel offsets from the centroid.
    """
    s = float(wgt.sum())
    if s <= 0.0:
        return (s, np.full(2, np.nan), np.full((2, 2), np.nan)) + ((np.full((2, 2, 2), np.nan),)
                                                                   if third else ())
    ys, xs = np.arange(wgt.shape[0], dtype=float), np.arange(wgt.shape[1], dtype=float)
    mu = np.array([wgt.sum(axis=0) @ xs, wgt.sum(axis=1) @ ys]) / s
    order = 4 if third else 3
    Pu = np.vander(xs - mu[0], order, increasing=True)           # (w, order): 1, du, du², ...
    Pv = np.vander(ys - mu[1], order, increasing=True)
    M = Pv.T @ wgt @ Pu / s                                       # M[p, q] = E[dv^p du^q]
    cov = np.array([[M[0, 2], M[1, 1]], [M[1, 1], M[2, 0]]])
    centre = mu + np.asarray(offset, float)
    if not third:
        return s, centre, cov
    return s, centre, cov, M[_M3_NV, 3 - _M3_NV]


def detect_full_frame(image: np.ndarray, camera: Camera, app: Appearance,
                      origin: tuple[int, int] = (0, 0),
                      settings: DetectorSettings = DetectorSettings()) -> Detection:
    """Search all of `image` (pixel [0, 0] at `origin`): a decimated threshold finds the
    object, then `detect_in_window` measures it."""
    H, W = image.shape[:2]
    s = settings.coarse_step
    sub = image[::s, ::s]
    coarse = np.maximum(sub[..., 0], sub[..., 2])          # max(B, R): high on every object
    # (red alone is dark on the square's blue tapes, which can cut its decimated silhouette)
    mean = float(cv2.mean(coarse)[0])
    _, peak, _, _ = cv2.minMaxLoc(coarse)
    if peak - mean < settings.min_contrast:
        return _missed(f"no object: contrast {peak - mean:.0f} < {settings.min_contrast:.0f} DN",
                       (*origin, W, H))
    _, mask = cv2.threshold(coarse, mean + 0.5 * (peak - mean), 255, cv2.THRESH_BINARY)
    n, _, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    k = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    x, y, bw, bh, _ = stats[k]
    pad = 2 * s + settings.dilate_px + 2
    window = (origin[0] + x * s - pad, origin[1] + y * s - pad, bw * s + 2 * pad, bh * s + 2 * pad)
    return detect_in_window(image, camera, app, window, origin, settings)


def detect(image: np.ndarray, camera: Camera, app: Appearance,
           window: tuple[int, int, int, int] | None = None,
           origin: tuple[int, int] = (0, 0),
           settings: DetectorSettings = DetectorSettings()) -> Detection:
    """Detect in `window` (u0, v0, w, h) [px], or in all of `image` when it is None.

    `origin`: full-frame coordinates of image[0, 0] (a rendered window); default (0, 0).
    """
    if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
        return _missed(f"image must be BGR uint8 (h, w, 3), got {image.dtype} {image.shape}",
                       (0, 0, 0, 0))
    if window is None:
        return detect_full_frame(image, camera, app, origin, settings)
    return detect_in_window(image, camera, app, window, origin, settings)
