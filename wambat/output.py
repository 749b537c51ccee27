"""Printing results: JSON for machines, an indented listing for people, progress on stderr."""

from __future__ import annotations

import dataclasses
import enum
import json
import math
import sys
import time
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

__all__ = ["Progress", "print_human", "print_json", "to_jsonable"]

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


class Progress:
    """Progress of a long operation, reported on stderr (never on stdout, which holds results).

    On a terminal it redraws one line; elsewhere it prints a line at most every
    `interval` seconds. `enabled=False` silences it.
    """

    def __init__(self, desc: str, total: int | None = None, enabled: bool = True,
                 interval: float = 2.0, stream=None):
        self.desc = desc
        self.total = total
        self.enabled = enabled
        self.interval = interval
        self.stream = stream or sys.stderr
        self.count = 0
        self._start = time.perf_counter()
        self._last = -math.inf
        self._tty = hasattr(self.stream, "isatty") and self.stream.isatty()

    def update(self, n: int = 1) -> None:
        self.count += n
        now = time.perf_counter()
        done = self.total is not None and self.count >= self.total
        if self.enabled and (done or now - self._last >= (0.1 if self._tty else self.interval)):
            self._last = now
            self._draw(now, final=done)

    def _draw(self, now: float, final: bool = False) -> None:
        elapsed = now - self._start
        if self.total:
            frac = min(1.0, self.count / self.total)
            bar = "#" * int(30 * frac) + "-" * (30 - int(30 * frac))
            text = f"{self.desc} [{bar}] {self.count}/{self.total} {elapsed:.1f}s"
        else:
            text = f"{self.desc}: {self.count} {elapsed:.1f}s"
        end = "\n" if (final or not self._tty) else ""
        self.stream.write(("\r" if self._tty else "") + text + end)
        self.stream.flush()

    def iterate(self, items: Iterable[T]) -> Iterator[T]:
        for item in items:
            yield item
            self.update()

    def close(self) -> None:
        if self.enabled and self._tty and (self.total is None or self.count < self.total):
            self.stream.write("\n")
