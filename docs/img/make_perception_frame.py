"""Draw docs/img/perception_frame.png: a synthetic frame of the three objects, detected.

Run: .venv/bin/python docs/img/make_perception_frame.py
The frame is the design camera's (config/camera.toml) 2048 × 1088 image: the ball in
flight (6 m/s, 1 ms exposure), the dumbbell and the square at rest near corners of the
field; the thin lines are the 0.25 m grid of Π as the lens distorts it; crosses mark the
detected centres, arrows the detected orientations. Below, each object magnified 4 ×.
"""

import math
from pathlib import Path

import cv2
import numpy as np

from wambat.perception import Camera, Pose, appearance, render_frame
from wambat.perception.detect import detect
from wambat.sim.render import BACKGROUND, object_window

cam = Camera.from_config()
rng = np.random.default_rng(42)
scene = [("pingpong", Pose((1.2, 0.3), 0.0, (-6.0, 1.5)), 1e-3),
         ("dumbbell", Pose((3.3, 0.75), 0.6, (0.0, 0.0), 0.0), 0.0),
         ("square", Pose((-0.3, -0.7), 2.2), 0.0)]
frame = np.empty((cam.height, cam.width, 3))
frame[:] = BACKGROUND
windows = []
for name, pose, exposure in scene:
    app = appearance(name)
    win = object_window(cam, app, pose, exposure, margin=12)
    f = render_frame(cam, app, pose, window=win, exposure=exposure, noise_sigma=0.0)
    u0, v0, w, h = win
    frame[v0:v0 + h, u0:u0 + w] = f.image
    windows.append(win)
frame = np.clip(np.rint(frame + rng.normal(0.0, 2.0, frame.shape)), 0, 255).astype(np.uint8)
dets = [detect(frame, cam, appearance(n), window=w)
        for (n, _, _), w in zip(scene, windows, strict=True)]

out = frame.copy()
for x in np.arange(-1.5, 4.51, 0.25):          # the grid of Π, distorted by the lens
    pts = cam.project(np.stack([np.full(200, x), np.linspace(-1.6, 1.6, 200)], -1))
    cv2.polylines(out, [np.round(pts * 4).astype(np.int32)], False, (70, 70, 70), 1, cv2.LINE_AA, 2)
for y in np.arange(-1.5, 1.51, 0.25):
    pts = cam.project(np.stack([np.linspace(-1.6, 4.6, 300), np.full(300, y)], -1))
    cv2.polylines(out, [np.round(pts * 4).astype(np.int32)], False, (70, 70, 70), 1, cv2.LINE_AA, 2)
crops = []
for (name, pose, _), d, win in zip(scene, dets, windows, strict=True):
    u0, v0, w, h = win
    crop = cv2.resize(frame[v0:v0 + h, u0:u0 + w], None, fx=4, fy=4,
                      interpolation=cv2.INTER_NEAREST)
    c = (np.array(d.center) - [u0, v0]) * 4 + 1.5
    cv2.drawMarker(crop, tuple(int(round(v)) for v in c), (0, 255, 0), cv2.MARKER_CROSS, 16, 1)
    if not math.isnan(d.angle):
        arrow = 0.05 * np.array([math.cos(d.angle), math.sin(d.angle)])  # 5 cm in Π
        tip = cam.project(np.array(d.position) + arrow)
        t = (tip - [u0, v0]) * 4 + 1.5
        cv2.arrowedLine(crop, tuple(int(round(v)) for v in c), tuple(int(round(v)) for v in t),
                        (0, 255, 0), 2, cv2.LINE_AA, tipLength=0.2)
    err = np.linalg.norm(np.array(d.center) - cam.project(np.array(pose.position)))
    label = f"{name}: {err:.2f} px"
    if not math.isnan(d.angle):
        label += f", {math.degrees(abs(d.angle - pose.angle)):.2f} deg"
    cv2.putText(crop, label, (4, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 255), 1,
                cv2.LINE_AA)
    crops.append(crop)
    cv2.rectangle(out, (u0, v0), (u0 + w, v0 + h), (0, 200, 255), 2)
small = cv2.resize(out, (1024, 544), interpolation=cv2.INTER_AREA)
hmax = max(c.shape[0] for c in crops)
row = np.full((hmax, 1024, 3), 20, np.uint8)
x = 0
for c in crops:
    c = c[:, : max(0, min(c.shape[1], 1024 - x))]
    row[: c.shape[0], x : x + c.shape[1]] = c
    x += c.shape[1] + 16
path = Path(__file__).with_name("perception_frame.png")
cv2.imwrite(str(path), np.vstack([small, row]))
print(path, [(d.found, d.reason) for d in dets])
