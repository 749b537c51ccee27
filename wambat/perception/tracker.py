"""Tracking the object from frame to frame: a small window, and a full-frame search when lost.

Li et al. (2012), as cited in Section 1.2.4 of Jia, Gardner, Mu (IJRR 2019): most frames
are processed in a small dynamic window around the predicted image position; when the
object is not found there (or there is no prediction yet) the whole frame is searched.
The prediction is the estimator's (its predicted position mapped into the image), or,
without one, the last image position advanced by the last image velocity.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from wambat.perception.appearance import Appearance, bounding_radius
from wambat.perception.detect import (
    Detection,
    DetectorSettings,
    detect_full_frame,
    detect_in_window,
)

if TYPE_CHECKING:
    from wambat.perception.camera import Camera

__all__ = ["TrackMode", "TrackState", "TrackStep", "track", "tracking_window"]


class TrackMode(str, enum.Enum):
    """Where the frame was searched."""

    WINDOW = "window"
    FULL = "full"


@dataclass(frozen=True)
class TrackState:
    """What the tracker remembers between frames (image coordinates [px])."""

    last: tuple[float, float] | None = None          # last detected centre
    velocity: tuple[float, float] = (0.0, 0.0)       # [px/frame]
    misses: int = 0                                  # frames since the last detection


@dataclass(frozen=True)
class TrackStep:
    """One frame's outcome: the detection, the new state and how the frame was searched."""

    detection: Detection
    state: TrackState
    mode: TrackMode
    window: tuple[int, int, int, int] | None          # the tracking window tried, if any


def tracking_window(camera: Camera, app: Appearance, center_px: Sequence[float] | np.ndarray,
                    margin_px: float = 20.0) -> tuple[int, int, int, int]:
    """Square window (u0, v0, w, h) [px] around `center_px` that holds the object plus a margin."""
    r = bounding_radius(app) / camera.metres_per_pixel() + margin_px
    u, v = center_px
    n = int(math.ceil(2 * r))
    return int(round(u - r)), int(round(v - r)), n, n


def track(image: np.ndarray, state: TrackState, camera: Camera, app: Appearance,
          predicted_px: tuple[float, float] | None = None, margin_px: float = 20.0,
          origin: tuple[int, int] = (0, 0),
          settings: DetectorSettings | None = None) -> TrackStep:
    """Detect the object in this frame, in a window around the prediction when there is one."""
    settings = settings if settings is not None else DetectorSettings()
    guess = predicted_px
    if guess is None and state.last is not None:
        guess = (state.last[0] + state.velocity[0] * (state.misses + 1),
                 state.last[1] + state.velocity[1] * (state.misses + 1))
    window = None
    det = None
    mode = TrackMode.FULL
    if guess is not None and np.all(np.isfinite(guess)):
        window = tracking_window(camera, app, guess, margin_px)
        det = detect_in_window(image, camera, app, window, origin, settings)
        mode = TrackMode.WINDOW
    if det is None or not det.found:
        det = detect_full_frame(image, camera, app, origin, settings)
        mode = TrackMode.FULL
    if det.found:
        if state.last is not None:
            steps = state.misses + 1
            vel = ((det.center[0] - state.last[0]) / steps, (det.center[1] - state.last[1]) / steps)
        else:
            vel = (0.0, 0.0)
        new = TrackState(last=det.center, velocity=vel, misses=0)
    else:
        new = TrackState(last=state.last, velocity=state.velocity, misses=state.misses + 1)
    return TrackStep(detection=det, state=new, mode=mode, window=window)
