"""Benchmarks behind `wambat bench NAME`: each measures the real code path and returns a dict.

Each module here (not starting with `_`) defines `NAME`, `HELP`, optionally
`add_arguments(parser)`, and `run(args, progress_enabled) -> dict`. Use
`timeit_per_call` so that every benchmark times the same way.
"""

from __future__ import annotations

import importlib
import pkgutil
import time
from collections.abc import Callable
from types import ModuleType

__all__ = ["load_benchmarks", "timeit_per_call"]


def load_benchmarks() -> dict[str, ModuleType]:
    """The benchmark modules by name."""
    found = {}
    for info in pkgutil.iter_modules(__path__):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{__name__}.{info.name}")
        found[module.NAME] = module
    return dict(sorted(found.items()))



def timeit_per_call(fn: Callable[[], object], min_time: float = 0.2, repeat: int = 5) -> dict:
    """Time `fn()`; returns the best and median seconds per call over `repeat` runs.

    Each run calls `fn` in a loop long enough to last about `min_time` / `repeat` s.
    """
    fn()  # warm-up (imports, caches)
    t0 = time.perf_counter()
    fn()
    one = max(time.perf_counter() - t0, 1e-9)
    number = max(1, int(min_time / repeat / one))
    runs = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        runs.append((time.perf_counter() - t0) / number)
    runs.sort()
    return {"best_s": runs[0], "median_s": runs[len(runs) // 2], "calls_per_run": number}
