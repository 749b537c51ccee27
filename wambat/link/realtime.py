"""Real-time conditions for the link's processes: SCHED_FIFO, locked memory, a quiet collector.

What a real-time arm loop on Linux asks of its process (as libbarrett's loop runs), for the arm
server and for a planner client alike:

- `set_fifo(priority)`: the calling thread under SCHED_FIFO `priority` (1-49), so other work
  on the machine does not keep it waiting for a core (needs root or CAP_SYS_NICE);
- `lock_memory()`: `mlockall(MCL_CURRENT | MCL_FUTURE)` through the C library, so none of
  the process's pages is paged out and faulted back in mid-stream (no-op where unavailable;
  opt-in: with no swap it buys nothing, and every later mapping is faulted in whole);
- `quiet_collector()`: every object alive after the warm-up moved out of the garbage
  collector's view (`gc.collect()` then `gc.freeze()`). Python's full (generation-2)
  collection traverses every tracked object of the process: with numba, NumPy and the
  model loaded that took 70-170 ms of CPU on this machine, long enough to make a segment
  late (measured: docs/arm-link.md, "the client's stall"). After the freeze a full
  collection traverses only what was allocated since, the objects of the last few cycles.
- `GcPauses`: records the collector's pauses per generation (count, longest) while active,
  for the figures that say whether a stall was the collector's.

All of it is opt-in and reports whether it took; none raises where the system refuses.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import gc
import os
import time
from dataclasses import dataclass

from wambat.errors import InputError

__all__ = ["FIFO_MAX", "GcPauses", "RealtimeState", "enter_realtime", "lock_memory",
           "quiet_collector", "set_fifo"]

FIFO_MAX = 49          # highest SCHED_FIFO priority asked for (below the kernel's threads)
MCL_CURRENT = 1        # <sys/mman.h>: lock the pages mapped now
MCL_FUTURE = 2         # ... and those mapped later
GENERATIONS = 3        # CPython's collector generations 0, 1, 2


@dataclass(frozen=True)
class RealtimeState:
    """What `enter_realtime` obtained: SCHED_FIFO on the calling thread, locked memory, the
    collector's warm-up objects frozen (each False where not asked or not permitted)."""

    fifo: bool
    memory_locked: bool
    collector_frozen: bool


def set_fifo(priority: int) -> bool:
    """The calling thread under SCHED_FIFO `priority` (0: leave it); whether that took.
    InputError unless 0 <= priority <= FIFO_MAX."""
    if not (isinstance(priority, int) and 0 <= priority <= FIFO_MAX):
        raise InputError(f"realtime priority {priority!r} must be an integer in [0, {FIFO_MAX}]")
    if priority == 0:
        return False
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
        return True
    except (OSError, AttributeError):
        return False


def lock_memory() -> bool:
    """mlockall(MCL_CURRENT | MCL_FUTURE) of this process; whether it took (False where the
    C library has no mlockall or the system refuses, e.g. RLIMIT_MEMLOCK)."""
    name = ctypes.util.find_library("c")
    if name is None:
        return False
    try:
        libc = ctypes.CDLL(name, use_errno=True)
        return int(libc.mlockall(MCL_CURRENT | MCL_FUTURE)) == 0
    except (OSError, AttributeError):
        return False


def quiet_collector() -> bool:
    """Collect, then freeze every surviving object (`gc.freeze`): later full collections
    traverse only objects allocated after this call. Returns True."""
    gc.collect()
    gc.freeze()
    return True


def enter_realtime(priority: int, lock: bool = False) -> RealtimeState:
    """For a process about to stream (after its warm-up): with priority > 0 the calling thread
    under SCHED_FIFO and the collector quieted, and with `lock` the memory locked; with
    priority 0, nothing."""
    if priority == 0:
        set_fifo(0)                     # validates
        return RealtimeState(False, False, False)
    fifo = set_fifo(priority)
    return RealtimeState(fifo, lock_memory() if lock else False, quiet_collector())


class GcPauses:
    """The collector's pauses while active (a context manager; `gc.callbacks`): `counts` and
    `longest` [s] per generation (3,). Process-wide, like the collector."""

    def __init__(self) -> None:
        self.counts = [0] * GENERATIONS
        self.longest = [0.0] * GENERATIONS
        self._started = 0.0

    def _callback(self, phase: str, info: dict) -> None:
        if phase == "start":
            self._started = time.perf_counter()
            return
        g = int(info.get("generation", 0))
        self.counts[g] += 1
        self.longest[g] = max(self.longest[g], time.perf_counter() - self._started)

    def __enter__(self) -> GcPauses:
        gc.callbacks.append(self._callback)
        return self

    def __exit__(self, *exc) -> None:
        if self._callback in gc.callbacks:
            gc.callbacks.remove(self._callback)

    def summary(self) -> dict:
        """{"collections": counts, "longest_ms": per generation} for JSON."""
        return {"collections": list(self.counts),
                "longest_ms": [round(s * 1e3, 3) for s in self.longest]}
