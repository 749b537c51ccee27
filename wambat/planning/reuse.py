"""Task tables kept from one planning cycle to the next (Algorithm 1's consecutive frames).

A task table (`wambat.planning.task_table`) answers the sign test of (53) for flights from the
object's predicted centre p(t*) to the target d; it does not depend on t* itself (the flight
model (35) is time invariant). Flight under (35) does not depend on position either, so a
table built for p_old serves a later p(t*) exactly as the table for the target shifted by
δ = p(t*) − p_old. When ‖δ‖ ≤ `shift` and the table covers the spins and launch angles the new
cells produce, the table is reused: the region's sign tests are then those of a target ‖δ‖
away — below the table's own interpolation error for δ ≤ 1 mm (a speed error of
`TABLE_TOLERANCE` = 1e-3 m/s moves the crossing by ≈ 0.4 mm at d_x ≈ 2.2 m). This happens
when the batting time is kept from frame to frame (the running plan's t*, Algorithm 1 line 7)
and the estimate moves p(t*) little. The poses, reachable sets and cells are always solved
anew, and the chosen state's ω1 is solved again with the predictor from the current p(t*)
and its crossing checked (1 mm), as without reuse. `hits` and `lookups` count what happened
(`docs/planner.md`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from wambat.planning.task_table import TaskTable

__all__ = ["TableReuse", "covers"]

KEPT = 16            # tables kept (a cycle tries at most `max_tries` batting times)
COVER_SLACK = 1e-9   # [rad/s], [rad] round-off allowed at the edge of a table's range
ALPHA_CAP = math.pi / 2 - 1e-3   # [rad] no table reaches higher launch angles (task_table's
                                 # grid stops there): a range above it is covered at the cap


@dataclass(frozen=True)
class _Entry:
    kind: str
    position: np.ndarray     # p(t*) the table was built for (2,) [m]
    table: TaskTable

    @property
    def x(self) -> float:
        return float(self.position[0])

    @property
    def y(self) -> float:
        return float(self.position[1])


@dataclass
class TableReuse:
    """The tables of the last cycles of one planner (mutable: a cache, not a value)."""

    shift: float                                    # [m] largest ‖δ‖ reused
    entries: list[_Entry] = field(default_factory=list)
    hits: int = 0
    lookups: int = 0

    def lookup(self, kind: str, position: np.ndarray, spin: tuple[float, float],
               alpha_max: float) -> TaskTable | None:
        """A kept table of `kind` for p(t*) = position (2,) [m] covering the spins [spin]
        [rad/s] and launch angles up to alpha_max [rad], else None (counted)."""
        table = self.kept(kind, position)
        if table is not None and not covers(table, spin, alpha_max):
            table = None
        self.count(table is not None)
        return table

    def kept(self, kind: str, position: np.ndarray) -> TaskTable | None:
        """The latest kept table of `kind` built within `shift` of position (not yet checked
        for its range, not counted). An entry farther than `shift` along x or y is passed
        over without the norm (‖δ‖ ≥ max(|δx|, |δy|), so the norm's verdict is the same)."""
        px, py = float(position[0]), float(position[1])
        for e in reversed(self.entries):
            if e.kind != kind:
                continue
            dx, dy = px - e.x, py - e.y
            if abs(dx) > self.shift or abs(dy) > self.shift:
                continue
            if float(np.hypot(dx, dy)) <= self.shift:
                return e.table
        return None

    def count(self, hit: bool) -> None:
        """Count one lookup, and a hit."""
        self.lookups += 1
        self.hits += int(hit)

    def store(self, kind: str, position: np.ndarray, table: TaskTable) -> None:
        """Keep `table` (built for p(t*) = position); the oldest beyond `KEPT` go."""
        self.entries.append(_Entry(kind, np.array(position, float), table))
        del self.entries[:-KEPT]


def covers(table: TaskTable, spin: tuple[float, float], alpha_max: float) -> bool:
    """Whether `table` answers every impact with spins in [spin] [rad/s] and launch angles up
    to alpha_max [rad] (those above `ALPHA_CAP` are above every table)."""
    return bool(table.spin[0] - COVER_SLACK <= spin[0] and spin[1] <= table.spin[-1] + COVER_SLACK
                and min(alpha_max, ALPHA_CAP) <= table.alpha[-1] + COVER_SLACK)
