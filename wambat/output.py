"""Printing results: JSON for machines, an indented listing for people, progress on stderr."""

from __future__ import annotations

import contextlib
import dataclasses
import enum
import json
import math
import sys
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

__all__ = ["Progress", "atomic_path", "check_folder", "check_plot_file", "plot_formats",
           "print_human", "print_json", "save_figure", "say", "to_jsonable", "write_text"]

T = TypeVar("T")


def to_jsonable(obj: Any) -> Any:
    """Convert numpy values, dataclasses, enums and paths into plain JSON types.

    Non-finite floats become None (JSON has no NaN).
    """
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_jsonable(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, Mapping):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return to_jsonable(obj.item())
    if isinstance(obj, enum.Enum):
        return obj.value
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def say(text: str, end: str = "\n") -> None:
    """Write `text` to stderr if it can still be written (it may be closed, full or gone):
    a message for a person never costs a result."""
    try:
        sys.stderr.write(text + end)
        sys.stderr.flush()
    except (AttributeError, OSError, ValueError):
        pass


def print_json(result: Any, stream=None) -> None:
    """Print `result` as one JSON document."""
    stream = stream or sys.stdout
    json.dump(to_jsonable(result), stream, indent=2, allow_nan=False)
    stream.write("\n")


def _human_lines(obj: Any, indent: int = 0) -> Iterator[str]:
    pad = "  " * indent
    if isinstance(obj, dict):
        for k, v in obj.items():
            if isinstance(v, (dict, list)) and v and not _is_flat_list(v):
                yield f"{pad}{k}:"
                yield from _human_lines(v, indent + 1)
            else:
                yield f"{pad}{k}: {_scalar(v)}"
    elif isinstance(obj, list) and not _is_flat_list(obj):
        for i, v in enumerate(obj):
            yield f"{pad}- [{i}]"
            yield from _human_lines(v, indent + 1)
    else:
        yield f"{pad}{_scalar(obj)}"


def _is_flat_list(v: Any) -> bool:
    return isinstance(v, list) and all(not isinstance(x, (dict, list)) for x in v)


def _scalar(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, list):
        return "[" + ", ".join(_scalar(x) for x in v) + "]"
    return "null" if v is None else str(v)


def print_human(result: Any, stream=None) -> None:
    """Print `result` as an indented listing."""
    stream = stream or sys.stdout
    for line in _human_lines(to_jsonable(result)):
        stream.write(line + "\n")


class _SafeStream:
    """A stream that stops writing, silently, at its first failure (closed, full, gone).

    Progress is a side channel: a stderr that is closed (`2>&-`), full (`2>/dev/full`) or whose
    reader left must never cost the result. `failed` says whether it gave up.
    """

    def __init__(self, stream: Any):
        self.stream = stream
        self.failed = stream is None

    def write(self, text: str) -> int:
        if not self.failed:
            try:
                self.stream.write(text)
            except (OSError, ValueError, AttributeError):
                self.failed = True
        return len(text)

    def flush(self) -> None:
        if not self.failed:
            try:
                self.stream.flush()
            except (OSError, ValueError, AttributeError):
                self.failed = True

    def isatty(self) -> bool:
        try:
            return bool(self.stream.isatty())
        except (OSError, ValueError, AttributeError):
            return False


class Progress:
    """Progress of a long operation on stderr (never on stdout, which holds results), via tqdm.

    On a terminal tqdm redraws one line (at most every 0.1 s); elsewhere (a file, a pipe) a
    line is printed at most every `interval` seconds. A closed, full or vanished stream turns
    the bar off without an error. `enabled=False` silences it.
    """

    def __init__(self, desc: str, total: int | None = None, enabled: bool = True,
                 interval: float = 2.0, stream=None):
        self.desc = desc
        self.total = total
        self.enabled = enabled
        self.count = 0
        self.stream = _SafeStream(stream if stream is not None else sys.stderr)
        self._bar = None
        if enabled and not self.stream.failed:
            from tqdm import tqdm  # imported by the first bar, not by `wambat --help`

            tty = self.stream.isatty()
            self._bar = tqdm(total=total, desc=desc, file=self.stream if tty else _Lines(self),
                             mininterval=0.1 if tty else interval, ascii=not tty,
                             dynamic_ncols=tty, leave=True)

    def update(self, n: int = 1) -> None:
        self.count += n
        if self._bar is not None:
            self._bar.update(n)

    def iterate(self, items: Iterable[T]) -> Iterator[T]:
        for item in items:
            yield item
            self.update()

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None


class _Lines:
    """tqdm's redraws ("\\r" + text) as whole lines, for a stream that is not a terminal."""

    def __init__(self, progress: Progress):
        self.progress = progress

    def write(self, text: str) -> int:
        line = text.replace("\r", "").strip()
        if line:
            self.progress.stream.write(line + "\n")
        return len(text)

    def flush(self) -> None:
        self.progress.stream.flush()


# ----------------------------------------------------------------------------- files


def _writable_folder(folder: Path) -> str | None:
    """None if a file can be created in `folder`, else why not (probed: root ignores modes)."""
    import tempfile

    if not folder.is_dir():
        return f"the folder {str(folder)!r} does not exist"
    try:
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as err:
        return f"the folder {str(folder)!r} is not writable ({err.strerror or err})"
    return None


def check_folder(path: str | Path, name: str = "folder") -> Path:
    """`path` as an output folder, checked before any work: InputError naming it if it cannot be.

    The folder may exist (then it must be a writable folder, not a file) or not (then its
    nearest existing parent must be a writable folder); nothing is created here.
    """
    from wambat.errors import InputError

    path = Path(path)
    if path.exists() and not path.is_dir():
        raise InputError(f"{name} = {str(path)!r} is a file, not a folder")
    parent = path
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if parent.exists() and not parent.is_dir():
        raise InputError(f"{name} = {str(path)!r}: {str(parent)!r} is a file, not a folder")
    why = _writable_folder(parent)
    if why:
        raise InputError(f"{name} = {str(path)!r}: {why}")
    return path


def plot_formats() -> tuple[str, ...]:
    """File suffixes (without the dot) that matplotlib's savefig writes."""
    from matplotlib.backend_bases import FigureCanvasBase

    return tuple(sorted(FigureCanvasBase.get_supported_filetypes()))


def check_plot_file(path: str | Path, name: str = "plot") -> Path:
    """`path` as a figure to write, checked before any work: InputError naming it otherwise.

    Its suffix must be a format matplotlib writes, it must not be a folder, and its folder must
    exist and be writable.
    """
    from wambat.errors import InputError

    path = Path(path)
    formats = plot_formats()
    if path.suffix[1:].lower() not in formats:
        raise InputError(f"{name} = {str(path)!r} must end in a format matplotlib writes "
                         f"(.{', .'.join(formats)})")
    if path.is_dir():
        raise InputError(f"{name} = {str(path)!r} is a folder, not a file")
    why = _writable_folder(path.parent)
    if why:
        raise InputError(f"{name} = {str(path)!r}: {why}")
    return path


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary name beside `path` (same suffix) that replaces `path` only on success.

    Nothing half-written is left behind: if the block raises, the temporary file is removed
    and `path` is untouched.
    """
    import os
    import secrets

    path = Path(path)
    tmp = path.with_name(f".{path.stem}.{secrets.token_hex(6)}.partial{path.suffix}")
    try:
        yield tmp  # the writer creates it (with the usual permissions)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_text(path: str | Path, text: str) -> Path:
    """Write `text` to `path` through a temporary file (see `atomic_path`). Returns the path."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return Path(path)


def save_figure(fig: Any, path: str | Path, **options: Any) -> Path:
    """`fig.savefig` through a temporary file (see `atomic_path`); the format from the suffix."""
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=path.suffix[1:].lower() or None, **options)
    return path
