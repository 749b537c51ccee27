"""The browser view in a real browser: headless Chromium opens the live viewer and the static
page, scrubs the swing to two instants, and the screenshots show the arm, the bat, the object
and the target where the scene puts them (pixels of their colours around the points the
camera projects them to), different between the two instants; the static page renders offline
after the server has stopped. Fails, not skips, under CI when the browser cannot run."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from tests.viewer.browser import browser, open_page, shot
from tests.viewer.helpers import synthetic_scene
from wambat.viewer.view import SwingView

SHOTS_ENV = "WAMBAT_VIEWER_SHOTS"   # a folder to keep the screenshots in (for docs/viewer.md)
_WINDOW = 3                         # [px] half size of the window searched around a point
_FOLLOW = 0.06                      # [s] the second instant: this long after t*


def _classes(img: np.ndarray) -> dict[str, np.ndarray]:
    """Masks (H, W) of the drawn colours: the lit grey arm and white ball (bright, neutral),
    the bat's wood (URDF 0.80 0.60 0.35: red over green over blue), the target's red."""
    rgb = img.astype(int)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    spread = rgb.max(axis=-1) - rgb.min(axis=-1)
    return {"neutral": (rgb.min(axis=-1) > 110) & (spread < 40),
            "wood": (r > 110) & (r > g + 15) & (g > b + 15),
            "red": (r > 150) & (g < 90) & (b < 90)}


def _has(mask: np.ndarray, px: np.ndarray, need: int = 3) -> bool:
    c, r = (int(round(v)) for v in px)
    win = mask[max(r - _WINDOW, 0):r + _WINDOW + 1, max(c - _WINDOW, 0):c + _WINDOW + 1]
    return int(win.sum()) >= need


def _points(arm, scene, k: int) -> dict[str, np.ndarray]:
    """Points of Π [m] at sample k: the elbow, along the forearm, the bat's middle, the object."""
    phi = scene.phi[k]
    elbow = arm.l1 * np.array([np.cos(phi[0]), np.sin(phi[0])])
    mount = arm.link2_end(phi)
    bat = mount - scene.side * 0.5 * arm.l_b * arm.tangent(phi, scene.side)
    return {"elbow": elbow, "forearm": elbow + 0.75 * (mount - elbow), "bat": bat,
            "object": scene.object_position[k]}


@pytest.fixture(scope="module")
def chromium():
    """One headless Chromium for the module (skips, or fails under CI, when it cannot run)."""
    with browser() as b:
        yield b


@pytest.fixture(scope="module")
def swing(arm, chromium, tmp_path_factory):
    """A swing scene (the demo's batting state, `helpers`), two instants (a quarter into the
    swing, and just after t*: the follow-through law brakes from t*, so mid-swing lay only
    11 px from the bat then), and four screenshots: the live view and the static page
    (opened offline after the server stopped) at each."""
    scene = synthetic_scene(arm)
    instants = (scene.index_at(scene.t_a + 0.25 * (scene.t_star - scene.t_a)),
                scene.index_at(scene.t_star + _FOLLOW))
    html = tmp_path_factory.mktemp("viewer") / "swing.html"
    shots = {}
    with SwingView(arm, scene) as view:
        page = open_page(chromium, view.url)
        for k in instants:
            shots["live", k] = shot(page, scene.t[k] - scene.t_a)
        page.context.close()
        view.write_html(html)
        camera, pid = view.camera, view.server_pid
    page = open_page(chromium, html.as_uri(), offline=True)
    for k in instants:
        shots["static", k] = shot(page, scene.t[k] - scene.t_a)
    page.context.close()
    keep = os.environ.get(SHOTS_ENV)
    if keep:
        from PIL import Image

        Path(keep).mkdir(parents=True, exist_ok=True)
        for (kind, k), img in shots.items():
            Image.fromarray(img).save(Path(keep) / f"{kind}_{scene.t[k]:.3f}s.png")
    return {"scene": scene, "instants": instants, "shots": shots, "camera": camera,
            "pid": pid, "html": html}


@pytest.mark.parametrize("kind", ["live", "static"])
def test_arm_bat_object_target_drawn_where_the_scene_puts_them(arm, swing, kind):
    scene, camera = swing["scene"], swing["camera"]
    target_px = camera.pixel(scene.target.point)
    for k in swing["instants"]:
        masks = _classes(swing["shots"][kind, k])
        px = {name: camera.pixel(p) for name, p in _points(arm, scene, k).items()}
        assert _has(masks["neutral"], px["elbow"]), (kind, k, "elbow", px["elbow"])
        assert _has(masks["neutral"], px["forearm"]), (kind, k, "forearm", px["forearm"])
        assert _has(masks["wood"], px["bat"]), (kind, k, "bat", px["bat"])
        assert _has(masks["neutral"], px["object"]), (kind, k, "object", px["object"])
        assert _has(masks["red"], target_px), (kind, k, "target", target_px)
        # not a canvas painted one colour: the background dominates, the drawing is a part
        assert 0.002 < masks["neutral"].mean() < 0.2, masks["neutral"].mean()


@pytest.mark.parametrize("kind", ["live", "static"])
def test_the_two_instants_differ_where_the_bat_and_object_moved(arm, swing, kind):
    scene, camera = swing["scene"], swing["camera"]
    k1, k2 = swing["instants"]
    first, second = (_classes(swing["shots"][kind, k]) for k in (k1, k2))
    p1 = {n: camera.pixel(p) for n, p in _points(arm, scene, k1).items()}
    p2 = {n: camera.pixel(p) for n, p in _points(arm, scene, k2).items()}
    assert np.linalg.norm(p1["bat"] - p2["bat"]) > 4 * _WINDOW      # they did move apart
    assert np.linalg.norm(p1["object"] - p2["object"]) > 4 * _WINDOW
    assert not _has(second["wood"], p1["bat"]) and not _has(first["wood"], p2["bat"])
    assert not _has(second["neutral"], p1["object"], need=6)
    changed = np.any(swing["shots"][kind, k1] != swing["shots"][kind, k2], axis=-1)
    assert changed.sum() > 200, changed.sum()


def test_live_and_static_pages_agree(swing):
    """The static page is the live scene: the same drawing at the same instant."""
    for k in swing["instants"]:
        live, static = (_classes(swing["shots"][kind, k]) for kind in ("live", "static"))
        for name in ("neutral", "wood", "red"):
            a, b = live[name], static[name]
            assert (a ^ b).sum() <= 0.05 * max(a.sum(), 1), name


def test_server_stopped_when_the_view_closed(swing):
    with pytest.raises(ProcessLookupError):
        os.kill(swing["pid"], 0)
    assert swing["html"].stat().st_size > 500_000      # meshcat's script is in the page


def _body_point(scene, k: int, body_xy) -> np.ndarray:
    """A point given in the object's body frame (x, y) [m], in Π at sample k."""
    c, s = np.cos(scene.object_angle[k]), np.sin(scene.object_angle[k])
    x, y = body_xy
    return scene.object_position[k] + np.array([c * x - s * y, s * x + c * y])


@pytest.mark.parametrize("obj, target", [("dumbbell", "pins"), ("square", "net")])
def test_other_objects_with_their_markers_and_targets(arm, chromium, tmp_path, obj, target):
    """The dumbbell's orange marker ball on its body +x, the square's blue T on its cork, the
    three pins and the net's opening at their positions (the static page, offline)."""
    import dataclasses

    from wambat.perception.appearance import appearance
    from wambat.viewer.adapters import place_target

    base = synthetic_scene(arm)
    scene = dataclasses.replace(base, appearance=appearance(obj), target=place_target(target),
                                object_angle=np.linspace(0.0, 3.0, len(base.t)))
    k = scene.index_at(0.5 * (scene.t_a + scene.t_star))
    page_file = tmp_path / f"{obj}.html"
    with SwingView(arm, scene) as view:
        view.write_html(page_file)
        camera = view.camera
    page = open_page(chromium, page_file.as_uri(), offline=True)
    img = shot(page, scene.t[k] - scene.t_a).astype(int)
    page.context.close()
    r, g, bl = img[..., 0], img[..., 1], img[..., 2]
    red = _classes(img.astype(np.uint8))["red"]
    app = scene.appearance
    if obj == "dumbbell":
        orange = (r > 170) & (g > 70) & (g < 170) & (bl < 90)
        white = _classes(img.astype(np.uint8))["neutral"]
        assert _has(orange, camera.pixel(_body_point(scene, k, (app.ball_offset, 0.0))))
        assert not _has(orange, camera.pixel(_body_point(scene, k, (-app.ball_offset, 0.0))))
        assert _has(white, camera.pixel(_body_point(scene, k, (-app.ball_offset, 0.0))))
        pitch = scene.target.target.size["width"] + scene.target.target.size["spacing"]
        for dx in (-pitch, 0.0, pitch):
            assert _has(red, camera.pixel(scene.target.point + [dx, 0.0])), dx
    else:
        blue = (bl > r + 50) & (bl > 100)
        cork = (r > 110) & (r > g + 15) & (g > bl + 15)
        assert _has(blue, camera.pixel(_body_point(scene, k, (0.0, 0.0))))     # the T's stem
        assert _has(cork, camera.pixel(_body_point(scene, k, (-0.35 * app.edge, 0.3 * app.edge))))
        assert _has(red, camera.pixel(scene.target.point))                      # the opening
