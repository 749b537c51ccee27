"""The camera in the loop: frame times, latency, and what each frame measures.

Frames are exposed at t_k = k / fps + j_k, j_k ~ U[−jitter, jitter] (142 fps, ±0.2 ms by
default) and their measurement reaches the planner at t_k + τ_p (τ_p = 3.25 ms, Appendix G).
Two modes (`CAMERA_MODES`):

- "measurement": the true centre in Π plus N(0, R) per axis (R = 1.11e-5 m², Appendix D)
  and, for the dumbbell and the square, the true angle plus N(0, σ_θ²) (1.5°), wrapped to
  (−π, π] as the detector reports it; a centre outside the image is not seen;
- "rendered": the frame is ray-cast by `wambat.sim.render` (motion blur over the exposure,
  sensor noise scaled by the camera factor) in a tracking window around the last
  detection (`wambat.perception.tracker.track`: the full frame when lost), detected by
  `wambat.perception.detect` and mapped to Π by the camera model; as in the demo, N(0, R)
  is added to the mapped centre, since the paper's R covers the calibration map's, the
  timing's and the lens's errors that the exact renderer does not make.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wambat.config import ObjectConfig
from wambat.errors import InputError
from wambat.perception.appearance import appearance
from wambat.perception.camera import Camera
from wambat.perception.tracker import TrackState, track
from wambat.sim.flight import BodyState

__all__ = ["CAMERA_MODES", "Observation", "SimCamera", "frame_times"]

CAMERA_MODES = ("measurement", "rendered")
EXPOSURE = 1.0e-3          # [s] shutter time of a rendered frame
SENSOR_NOISE = 2.0         # [DN] the renderer's sensor noise at camera factor 1


@dataclass(frozen=True)
class Observation:
    """One frame: exposure time, arrival time and what was measured (None: not seen)."""

    t: float                        # [s] mid-exposure
    arrival: float                  # [s] t + τ_p
    position: np.ndarray | None     # (2,) [m]
    angle: float | None             # [rad] in (−π, π]


def frame_times(rng: np.random.Generator, fps: float, jitter: float, t_end: float) -> np.ndarray:
    """Exposure times (K,) [s] on [0, t_end): k / fps plus uniform jitter of half-width `jitter`
    (a first frame jittered before 0 is dropped)."""
    if not (fps > 0 and math.isfinite(fps)):
        raise InputError(f"fps = {fps!r} must be > 0")
    if not 0.0 <= jitter < 0.5 / fps:
        raise InputError(f"jitter = {jitter!r} must lie in [0, half a frame period)")
    t = np.arange(0.0, t_end, 1.0 / fps)
    if jitter > 0:
        t = t + rng.uniform(-jitter, jitter, t.shape)
    return t[t >= 0.0]  # a frame exposed before the launch is not taken


class SimCamera:
    """Turns true object states into observations in one of `CAMERA_MODES`."""

    def __init__(self, mode: str, obj: ObjectConfig, rng: np.random.Generator, *,
                 position_variance: float, angle_sigma: float, latency: float,
                 camera_scale: float = 1.0, camera: Camera | None = None):
        if mode not in CAMERA_MODES:
            raise InputError(f"camera mode = {mode!r} must be one of {', '.join(CAMERA_MODES)}")
        self.mode, self.obj, self.rng = mode, obj, rng
        self.sigma = math.sqrt(position_variance)
        self.angle_sigma = angle_sigma
        self.latency = latency
        self.camera_scale = camera_scale
        self.camera = camera or Camera.from_config()
        self.app = appearance(obj)
        self.has_angle = obj.shape != "ball"
        self._track: TrackState | None = None

    def observe(self, state: BodyState) -> Observation:
        """The frame exposed at state.t of the object in the true `state`."""
        if self.mode == "measurement":
            return self._measure(state)
        return self._render(state)

    def _measure(self, s: BodyState) -> Observation:
        uv = self.camera.project(np.array(s.position))
        seen = bool(self.camera.in_image(uv))
        z = s.position + self.rng.normal(0.0, self.sigma, 2) if seen else None
        angle = None
        if seen and self.has_angle:
            angle = float(np.angle(np.exp(1j * (s.angle + self.rng.normal(0.0, self.angle_sigma)))))
        return Observation(s.t, s.t + self.latency, z, angle)

    def _render(self, s: BodyState) -> Observation:
        from wambat.sim.render import Pose, object_window, render_frame

        if not bool(self.camera.in_image(self.camera.project(np.array(s.position)))):
            return Observation(s.t, s.t + self.latency, None, None)
        pose = Pose(position=tuple(s.position), angle=s.angle, velocity=tuple(s.velocity),
                    angular_velocity=s.spin)
        window = object_window(self.camera, self.app, pose, EXPOSURE)
        u0, v0, w, h = window
        pad = 24
        window = (u0 - pad, v0 - pad, w + 2 * pad, h + 2 * pad)
        frame = render_frame(self.camera, self.app, pose, window=window, exposure=EXPOSURE,
                             noise_sigma=SENSOR_NOISE * self.camera_scale, rng=self.rng)
        state = self._track if self._track is not None else TrackState()
        step = track(frame.image, state, self.camera, self.app, origin=frame.origin)
        self._track = step.state
        det = step.detection
        if not det.found:
            return Observation(s.t, s.t + self.latency, None, None)
        z = np.array(det.position) + self.rng.normal(0.0, self.sigma, 2)
        angle = float(det.angle) if self.has_angle and math.isfinite(det.angle) else None
        return Observation(s.t, s.t + self.latency, z, angle)
