"""Show a scene for the commands: the live view for a while, the static page, nothing left.

`show(arm, scene, ...)` opens a `SwingView` (its own meshcat server on 127.0.0.1, free ports),
tells the URL on stderr at once (with `quiet` only when it serves), writes the static page when
asked, keeps the live view up for `hold` seconds at most (Ctrl-C ends it earlier; 0 = not at
all) and stops the server on every way out. Returns a `ShowResult` for the command's output.
"""

from __future__ import annotations

import signal
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from wambat.output import say
from wambat.validate import non_negative
from wambat.viewer.scene import SwingScene

__all__ = ["ShowResult", "show"]

_POLL = 0.2   # [s] the hold loop's sleep between checks


@dataclass(frozen=True)
class ShowResult:
    """What was shown: the live URL (valid while it was held), the static page, the swing."""

    url: str
    html: str | None
    held_s: float
    source: str
    t_a: float
    t_star: float | None     # None: a throw that was never struck
    t_end: float
    frames: int
    frame_rate: float

    def to_dict(self) -> dict:
        return dict(self.__dict__)


@contextmanager
def _terminate_as_interrupt() -> Iterator[None]:
    """While serving, SIGTERM and SIGHUP end the command as Ctrl-C does, so that the server is
    stopped on the way out (by default they end Python at once and leave it running)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum, frame):
        raise KeyboardInterrupt

    previous = {sig: signal.signal(sig, interrupt) for sig in (signal.SIGTERM, signal.SIGHUP)}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def show(arm, scene: SwingScene, html: Path | None = None, hold: float = 0.0,
         play: bool = True, quiet: bool = False) -> ShowResult:
    """Serve `scene` for up to `hold` seconds [s], writing the static page to `html` first."""
    from wambat.viewer.view import FRAME_RATE, SwingView

    non_negative("hold", hold)
    with _terminate_as_interrupt(), SwingView(arm, scene, play=play) as view:
        if not quiet or hold > 0:   # the URL is the point of serving: said even when quiet
            say(f"wambat: the swing is at {view.url} (scene: {scene.source})")
        written = str(view.write_html(html)) if html is not None else None
        if written and not quiet:
            say(f"wambat: static page {written} (opens offline)")
        start = time.monotonic()
        if hold > 0 and not quiet:
            say(f"wambat: serving for {hold:g} s; Ctrl-C stops")
        try:
            while time.monotonic() - start < hold:
                time.sleep(min(_POLL, max(hold - (time.monotonic() - start), 0.0)))
        except KeyboardInterrupt:
            pass
        held = time.monotonic() - start
        url = view.url
    return ShowResult(url=url, html=written, held_s=round(held, 3), source=scene.source,
                      t_a=scene.t_a, t_star=scene.t_star, t_end=scene.t_end,
                      frames=len(scene.t), frame_rate=float(FRAME_RATE))

