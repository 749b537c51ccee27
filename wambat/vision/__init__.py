"""Perception: the camera model, synthetic frames, detection, tracking and calibration.

Modules: `camera` (OpenCV pinhole model with distortion, image ↔ Π), `render`
(ray-cast synthetic frames of the three objects), `detect` (sub-pixel centroid and
orientation), `tracker` (windowed tracking with full-frame recovery), `grid_calibration`
(the paper's Appendix F mapping) and `cv_calibration` (OpenCV's calibration).
The detector is `wambat.vision.detect.detect` (not re-exported here, so that the name
`wambat.vision.detect` stays the module).
"""

from wambat.vision.camera import Camera, PlanePoints, default_camera
from wambat.vision.detect import Detection, DetectorSettings
from wambat.vision.render import Appearance, Frame, Pose, appearance, render_frame
from wambat.vision.tracker import TrackState, TrackStep, track

__all__ = ["Appearance", "Camera", "Detection", "DetectorSettings", "Frame", "PlanePoints", "Pose",
           "TrackState", "TrackStep", "appearance", "default_camera", "render_frame", "track"]
