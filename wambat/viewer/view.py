"""The browser view of one swing: a meshcat server of our own, the scene, its animation.

`SwingView(scene)` starts meshcat's server as a child process bound to 127.0.0.1 (meshcat
takes the next free ports when another preview holds its defaults), draws the scene
(`wambat.viewer.draw`), faces Π with an orthographic camera (`wambat.viewer.frames.OrthoView`)
and records the swing as a meshcat `Animation` at 500 frames per second: frame k is the 2 ms
knot t_a + k·2 ms, from t_a through t* to the end of the follow-through, the arm and the
object moving together; meshcat's controls play and scrub it (the scrubber reads seconds from
t_a). `static_html()` asks the server for a self-contained page that opens offline. `close()`
(or leaving the `with` block, or the interpreter's exit) stops the server process it started.
"""

from __future__ import annotations

import atexit
import contextlib
import io
import subprocess
from pathlib import Path

import meshcat
import meshcat.geometry as g
import numpy as np
import zmq
from meshcat.animation import Animation
from meshcat.servers.zmqserver import start_zmq_server_as_subprocess

from wambat.errors import StateError
from wambat.validate import positive
from wambat.viewer.draw import (
    COLOURS,
    arm_placements,
    draw_arm,
    draw_object,
    draw_static,
)
from wambat.viewer.frames import OrthoView, pose_matrix
from wambat.viewer.frames import plane_frame as measure_plane
from wambat.viewer.scene import KNOT, SwingScene

__all__ = ["ANSWER_TIMEOUT", "FRAME_RATE", "ROOT", "SwingView", "default_view", "scene_extent"]

FRAME_RATE = round(1.0 / KNOT)   # 500 frames/s: one animation frame per 2 ms knot
ROOT = "wambat"                  # meshcat path of everything the viewer draws
_MARGIN = 0.15                   # [m] around what is drawn, in the view
_STOP_TIMEOUT = 5.0              # [s] wait for the server to end before killing it
ANSWER_TIMEOUT = 60.0            # [s] default longest wait for one answer of the server


def scene_extent(arm, scene: SwingScene) -> tuple[np.ndarray, np.ndarray]:
    """Corners (lo, hi) (2,) [m] in Π of what is drawn: the arm over the swing (J1, elbow,
    mount, bat tip at every sample, the base down to its foot), flights, target, with a margin."""
    phi = scene.phi
    elbow = arm.l1 * np.stack([np.cos(phi[:, 0]), np.sin(phi[:, 0])], axis=-1)
    mount = arm.link2_end(phi)
    tip = mount - scene.side * arm.l_b * arm.tangent(phi, scene.side)
    foot = -arm.derived.origin[2] * np.asarray(arm.derived.y_axis)[2]   # URDF z = 0 in Π's y
    flights = [scene.incoming.position] + ([] if scene.outgoing is None
                                           else [scene.outgoing.position])
    pts = np.concatenate([elbow, mount, tip, *flights, scene.target.point[None],
                          [[0.0, 0.0], [0.0, foot]]])
    return pts.min(axis=0) - _MARGIN, pts.max(axis=0) + _MARGIN


def default_view(arm, scene: SwingScene, width_px: int = 1280, height_px: int = 720) -> OrthoView:
    """The camera that holds `scene_extent` in the image."""
    lo, hi = scene_extent(arm, scene)
    height = max(hi[1] - lo[1], (hi[0] - lo[0]) * height_px / width_px)
    return OrthoView(centre=tuple((lo + hi) / 2), height=float(height), width_px=width_px,
                     height_px=height_px)


class SwingView:
    """A live meshcat view of `scene` for `arm` (`wambat.model.arm.Arm`).

    camera: the orthographic view (default: `default_view`); play: start the animation when
    a page opens; answer_timeout [s]: longest wait for one answer of the server (then
    StateError, not a hang). The server is this object's child process: use
    `with SwingView(...) as v` or call `close()`.
    """

    def __init__(self, arm, scene: SwingScene, camera: OrthoView | None = None,
                 play: bool = False, answer_timeout: float = ANSWER_TIMEOUT):
        self.arm, self.scene = arm, scene
        self.camera = camera or default_view(arm, scene)
        self.frame = measure_plane(arm)
        self._timeout_ms = int(1000 * positive("answer_timeout", answer_timeout))
        self._proc: subprocess.Popen | None = None
        self.vis: meshcat.Visualizer | None = None
        try:
            self._proc, zmq_url, self._web_url = start_zmq_server_as_subprocess()
        except Exception as err:  # meshcat raises a bare Exception when no port is free
            raise StateError(f"the meshcat server did not start: {err}") from err
        atexit.register(self.close)
        try:
            with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its URL on stdout
                self.vis = meshcat.Visualizer(zmq_url=zmq_url)
            # a server that stops answering raises zmq.Again instead of hanging the command
            self.vis.window.zmq_socket.setsockopt(zmq.RCVTIMEO, self._timeout_ms)
            self._build(self.vis, play)
        except zmq.Again as err:
            self.close()
            raise self._silent() from err
        except BaseException:
            self.close()
            raise

    # ------------------------------------------------------------------ lifecycle
    def __enter__(self) -> SwingView:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def url(self) -> str:
        """The page of the live view (http://127.0.0.1:PORT/static/)."""
        return self._web_url

    @property
    def server_pid(self) -> int | None:
        """The server process's id while it runs, else None."""
        return self._proc.pid if self._proc is not None else None

    def close(self) -> None:
        """Stop the server process (terminate, then kill after a timeout); idempotent."""
        proc, self._proc = self._proc, None
        if proc is None:
            return
        atexit.unregister(self.close)
        if self.vis is not None:
            self.vis.window.zmq_socket.close(linger=0)
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout=_STOP_TIMEOUT)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=_STOP_TIMEOUT)
        for stream in (proc.stdout, proc.stderr):
            if stream is not None:
                stream.close()

    # ------------------------------------------------------------------ export
    def static_html(self) -> str:
        """A self-contained page of the scene and its animation (the server must run)."""
        if self._proc is None or self.vis is None:
            raise StateError("the meshcat server is stopped: static_html needs it running")
        if self._proc.poll() is not None:
            raise StateError(f"the meshcat server (pid {self._proc.pid}) exited with status "
                             f"{self._proc.returncode}: static_html needs it running")
        try:
            return self.vis.static_html()
        except zmq.Again as err:
            raise self._silent() from err

    def _silent(self) -> StateError:
        return StateError(f"the meshcat server did not answer within "
                          f"{self._timeout_ms / 1000:g} s")

    def write_html(self, path: Path | str) -> Path:
        """Write `static_html()` to `path`; returns the path."""
        out = Path(path)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(self.static_html(), encoding="utf-8")
        return out

    # ------------------------------------------------------------------ drawing
    def _build(self, vis: meshcat.Visualizer, play: bool) -> None:
        scene = self.scene
        vis["/Grid"].set_property("visible", False)
        vis["/Axes"].set_property("visible", False)
        bg = [c / 255 for c in COLOURS["background"]]
        vis["/Background"].set_property("top_color", bg)
        vis["/Background"].set_property("bottom_color", bg)
        self._set_camera(vis)
        root = vis[ROOT]
        draw_static(root["static"], self.frame, scene, scene_extent(self.arm, scene))
        self._visual = self.arm.geometry_models()[0]
        self._fixes = draw_arm(root["arm"], self._visual)
        draw_object(root["object/body"], scene.appearance)
        self._pose(root, 0)
        anim = Animation(default_framerate=FRAME_RATE)
        for k in range(len(scene.t)):
            with anim.at_frame(root, k) as f:
                self._pose(f, k)
        vis.set_animation(anim, play=play, repetitions=1)

    def _pose(self, root, k: int) -> None:
        """Set the arm's primitives and the object at sample k under `root`."""
        placements = arm_placements(self.arm, self._visual, self._fixes, self.scene.phi[k])
        for name, T in placements.items():
            root["arm"][name].set_transform(T)
        root["object"].set_transform(pose_matrix(self.frame, self.scene.object_position[k],
                                                 float(self.scene.object_angle[k])))

    def _set_camera(self, vis: meshcat.Visualizer) -> None:
        """Put the orthographic camera on Π's normal, looking at the view's centre.

        The camera orbits the world origin, so the viewer's root is shifted to put the view's
        centre there; the camera sits `distance` along Π's normal (meshcat's camera node is
        turned by Rx(π/2): world (x, y, z) is its local (x, z, −y)).
        """
        cam, frame = self.camera, self.frame
        centre_world = frame.to_world(np.asarray(cam.centre, dtype=float))
        shift = np.eye(4)
        shift[:3, 3] = -centre_world
        vis[ROOT].set_transform(shift)
        half_h, half_w = cam.height / 2, cam.width / 2
        vis["/Cameras/default/rotated"].set_object(g.OrthographicCamera(
            left=-half_w, right=half_w, top=half_h, bottom=-half_h, near=0.01,
            far=4 * cam.distance))
        eye = cam.distance * frame.normal
        vis["/Cameras/default/rotated/<object>"].set_property(
            "position", [float(eye[0]), float(eye[2]), float(-eye[1])])
