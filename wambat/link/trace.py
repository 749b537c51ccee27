"""Timestamps of each step of a segment's way through the arm server, for latency breakdowns.

Off by default (the server's hot path then only tests `trace is None`); `ArmServer(...,
trace=N)` (`wambat arm-server --trace N`, `wambat bench link --breakdown`) keeps the first N
segment messages' steps, each a `time.monotonic_ns()` [ns] (CLOCK_MONOTONIC, the clock the
client stamps its own steps with, so the two sides compare on one host):

    WOKE       the receive loop's wait (select) returned (busy-polling: the bytes in hand)
    RECEIVED   recv_into returned the bytes
    FRAMED     the header parsed and the whole message in the buffer
    VERIFIED   the HMAC-SHA256 tag compared
    SEQUENCED  the replay check passed (under the server's lock)
    CHECKED    the compiled parse-and-check gave its verdict (the lock taken)
    INSTALLED  installed as the motion the next tick runs (the status's `decided`)
    ACKED      the signed acknowledgement handed to the socket

`StepTrace.rows()` gives (n, 1 + len(Step)) int64: the message's sequence, then each step.
"""

from __future__ import annotations

import enum
import time

import numpy as np

__all__ = ["Step", "StepTrace"]


class Step(enum.IntEnum):
    WOKE = 0
    RECEIVED = 1
    FRAMED = 2
    VERIFIED = 3
    SEQUENCED = 4
    CHECKED = 5
    INSTALLED = 6
    ACKED = 7


class StepTrace:
    """The steps of up to `capacity` messages (preallocated; later messages are not kept)."""

    def __init__(self, capacity: int):
        if not (isinstance(capacity, int) and capacity > 0):
            from wambat.errors import InputError

            raise InputError(f"trace capacity = {capacity!r} must be a positive integer")
        self._rows = np.zeros((capacity, 1 + len(Step)), dtype=np.int64)
        self._row = np.zeros(len(Step), dtype=np.int64)
        self.count = 0

    def mark(self, step: Step) -> None:
        """The current message reached `step` now."""
        self._row[step] = time.monotonic_ns()

    def keep(self, sequence: int) -> None:
        """The current message's steps are complete: keep them (if there is room)."""
        if self.count < len(self._rows):
            self._rows[self.count, 0] = sequence
            self._rows[self.count, 1:] = self._row
            self.count += 1

    def rows(self) -> np.ndarray:
        """(count, 1 + len(Step)) int64: sequence, then the steps' times [ns]."""
        return self._rows[:self.count].copy()
