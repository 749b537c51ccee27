"""Task tables kept from one planning cycle to the next (Algorithm 1's consecutive frames).

A task table (`wambat.planning.task_table`) answers the sign test of (53) for flights from the
object's predicted centre p(t*) to the target d. Flight under (35) does not depend on
position, so a table built for p_old serves a later cycle's p(t*) exactly as the table for the
target shifted by δ = p(t*) − p_old. When the batting time t* is the same as in an earlier
cycle (the running plan's t*, Algorithm 1 line 7), ‖δ‖ ≤ `shift` and the table covers the spins
and launch angles the new cells produce, the table is reused: the region's sign tests are then
those of a target ‖δ‖ away — below the table's own interpolation error for δ ≤ 1 mm (a speed
error of `TABLE_TOLERANCE` = 1e-3 m/s moves the crossing by ≈ 0.4 mm at d_x ≈ 2.2 m). The
poses, reachable sets and cells are always solved anew, and the chosen state's ω1 is solved
again with the predictor from the current p(t*) and its crossing checked (1 mm), as without
reuse. With noisy estimates p(t*) moves between frames and the table is rebuilt more often;
`hits` and `lookups` count what happened (`docs/planner.md`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from wambat.planning.task_table import TaskTable

__all__ = ["TableReuse", "covers"]

SAME_T_STAR = 1e-9   # [s] batting times this close are the same
KEPT = 16            # tables kept (a cycle tries at most `max_tries` batting times)
COVER_SLACK = 1e-9   # [rad/s], [rad] round-off allowed at the edge of a table's range
ALPHA_CAP = math.pi / 2 - 1e-3   # [rad] no table reaches higher launch angles (task_table's
                                 # grid stops there): a range above it is covered at the cap


@dataclass(frozen=True)
class _Entry:
    kind: str
    t_star: float
    position: np.ndarray     # p(t*) the table was built for (2,) [m]
    table: TaskTable


@dataclass
class TableReuse:
    """The tables of the last cycles of one planner (mutable: a cache, not a value)."""

    shift: float                                    # [m] largest ‖δ‖ reused
    entries: list[_Entry] = field(default_factory=list)
    hits: int = 0
    lookups: int = 0

    def lookup(self, kind: str, t_star: float, position: np.ndarray,
               spin: tuple[float, float], alpha_max: float) -> TaskTable | None:
        """A kept table of `kind` at t* for p(t*) = position (2,) [m] covering the spins
        [spin] [rad/s] and launch angles up to alpha_max [rad], else None (counted)."""
        table = self.kept(kind, t_star, position)
        if table is not None and not covers(table, spin, alpha_max):
            table = None
        self.count(table is not None)
        return table

    def kept(self, kind: str, t_star: float, position: np.ndarray) -> TaskTable | None:
        """The latest kept table of `kind` at t* built within `shift` of position (not yet
        checked for its range, not counted)."""
        for e in reversed(self.entries):
            if (e.kind == kind and abs(e.t_star - t_star) <= SAME_T_STAR
                    and float(np.hypot(*(position - e.position))) <= self.shift):
                return e.table
        return None

    def count(self, hit: bool) -> None:
        """Count one lookup, and a hit."""
        self.lookups += 1
        self.hits += int(hit)

    def store(self, kind: str, t_star: float, position: np.ndarray, table: TaskTable) -> None:
        """Keep `table` (built for p(t*) = position at t*); the oldest beyond `KEPT` go."""
        self.entries.append(_Entry(kind, float(t_star), np.array(position, float), table))
        del self.entries[:-KEPT]


def covers(table: TaskTable, spin: tuple[float, float], alpha_max: float) -> bool:
    """Whether `table` answers every impact with spins in [spin] [rad/s] and launch angles up
    to alpha_max [rad] (those above `ALPHA_CAP` are above every table)."""
    return bool(table.spin[0] - COVER_SLACK <= spin[0] and spin[1] <= table.spin[-1] + COVER_SLACK
                and min(alpha_max, ALPHA_CAP) <= table.alpha[-1] + COVER_SLACK)
