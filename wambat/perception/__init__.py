"""Perception: the camera model, detection, tracking and calibration.

Synthetic frames for tests and the simulator are rendered by `wambat.sim.render`.

Modules: `camera` (OpenCV pinhole model with distortion, image ↔ Π), `appearance`
(what the detector knows of each object's look), `detect` (sub-pixel centroid and
orientation), `tracker` (windowed tracking with full-frame recovery), `grid_calibration`
(the paper's Appendix F mapping) and `cv_calibration` (OpenCV's calibration).
The detector is `wambat.perception.detect.detect` (not re-exported here, so that the name
`wambat.perception.detect` stays the module).
"""

from wambat.perception.appearance import Appearance, appearance
from wambat.perception.camera import Camera, PlanePoints, default_camera
from wambat.perception.detect import Detection, DetectorSettings
from wambat.perception.tracker import TrackState, TrackStep, track

__all__ = ["Appearance", "Camera", "Detection", "DetectorSettings", "PlanePoints", "TrackState",
           "TrackStep", "appearance", "default_camera", "track"]
