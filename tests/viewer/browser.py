"""Headless Chromium for the viewer's browser tests (Debian's `chromium`, driven by Playwright).

`browser()` yields a Playwright browser on /usr/bin/chromium with the flags that render meshcat's
WebGL through SwiftShader here (docs/viewer.md). When Chromium or Playwright is missing the tests
skip, except under CI (`CI=true`), where they fail. `shot()` opens a page, waits for the scene,
plays and pauses meshcat's animation (as a person pressing play, then pause), scrubs it to an
instant and returns the screenshot as an (H, W, 3) uint8 RGB array.
"""

from __future__ import annotations

import contextlib
import io
import os
import shutil
from collections.abc import Iterator

import numpy as np
import pytest
from PIL import Image

CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
                 "--disable-quic", "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--hide-scrollbars"]
VIEWPORT = {"width": 1280, "height": 720}
_SCENE_WAIT_MS = 15_000     # longest wait for the scene's arm to arrive over the websocket
_SETTLE_MS = 100            # [ms] a margin after the drawn frames, before the screenshot


def _unavailable(why: str) -> None:
    if os.environ.get("CI", "").lower() in ("1", "true", "yes"):
        pytest.fail(f"browser test cannot run under CI: {why}")
    pytest.skip(why)


@contextlib.contextmanager
def browser() -> Iterator[object]:
    """A headless Chromium, or skip (fail under CI) when it cannot start."""
    exe = shutil.which("chromium") or ("/usr/bin/chromium"
                                       if os.path.exists("/usr/bin/chromium") else None)
    if exe is None:
        _unavailable("Debian's chromium is not installed (make browser installs it)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _unavailable("playwright is not installed (pip install -e '.[test]')")
    with sync_playwright() as p:
        try:
            b = p.chromium.launch(executable_path=exe, args=CHROMIUM_ARGS)
        except Exception as err:  # noqa: BLE001 - any launch failure means: cannot run
            _unavailable(f"chromium did not start: {err}")
        try:
            yield b
        finally:
            b.close()


def open_page(b, url: str, offline: bool = False):
    """A page at `url` (in a context of its own, without network when `offline`) once
    meshcat's viewer holds the animation (a live scene comes over the websocket after load)."""
    page = b.new_context(viewport=VIEWPORT, offline=offline).new_page()
    page.goto(url)
    page.wait_for_function(
        "() => typeof viewer !== 'undefined' && viewer.animator.actions.length > 0",
        timeout=_SCENE_WAIT_MS)
    page.evaluate("() => { viewer.animator.play(); viewer.animator.pause(); }")
    return page


def shot(page, seconds_from_start: float) -> np.ndarray:
    """Scrub the animation to `seconds_from_start` (from t_a) and screenshot (H, W, 3) RGB."""
    page.evaluate(f"() => viewer.animator.seek({seconds_from_start:.6f})")
    # the seek marks the scene dirty; wait until the viewer has drawn it, then two more frames
    page.wait_for_function("() => !viewer.needs_render", timeout=_SCENE_WAIT_MS)
    page.evaluate("() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")
    page.wait_for_timeout(_SETTLE_MS)
    png = page.screenshot()
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))
