"""What one planner keeps between the state spaces of its cycles, reused for equal inputs only.

Consecutive camera frames plan at nearly the same batting time and the object's pose at t*
moves little, so parts of a state space (Sections 5, 6) recur bit for bit from one cycle to
the next. The per-pose impulse table (`wambat.planning.impulse_table`: Stronge's impulse of
Section 2 for each pose over the approach direction) depends on the poses' inverse inertia W
(57) and normals n̂ alone, with μ and e; for the ball n̂ and r_o are functions of the contact
window and θ_o only (the contact c = o_o + r_o moves with the centre, W and n̂ do not), and
in the bench 53 of 61 paper-mode tables had the same W and n̂ as an earlier cycle's. A kept
table is returned only when W, n̂, μ and e are equal to those it was built from, element by
element (`numpy.array_equal`), so the result is the table that would be built: nothing
found changes. `hits` and `lookups` count what happened (`docs/planner.md`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from wambat.planning.impulse_table import ImpulseTable, build_impulse_table

__all__ = ["SpaceMemo"]

KEPT = 4   # impulse tables kept (a cycle tries one or a few batting times)


@dataclass(frozen=True)
class _Impulses:
    W: np.ndarray            # (m, 2, 2) the inverse inertia the table was built from
    n: np.ndarray            # (m, 2) the normals
    mu: float                # friction coefficient
    e: float                 # restitution
    table: ImpulseTable


@dataclass
class SpaceMemo:
    """The impulse tables of one planner's last state spaces (mutable: a cache, not a value;
    the tables handed out are shared, and no caller writes to them)."""

    entries: list[_Impulses] = field(default_factory=list)
    hits: int = 0
    lookups: int = 0

    def impulse_table(self, W: np.ndarray, n: np.ndarray, mu: float, e: float) -> ImpulseTable:
        """`build_impulse_table(W, n, μ, e)` for W (m, 2, 2), n (m, 2): a kept table built
        from equal inputs, else a new one (kept; the oldest beyond `KEPT` go)."""
        self.lookups += 1
        for k in reversed(self.entries):
            if (k.mu == mu and k.e == e and k.n.shape == n.shape and np.array_equal(k.n, n)
                    and np.array_equal(k.W, W)):
                self.hits += 1
                return k.table
        table = build_impulse_table(W, n, mu, e)
        self.entries.append(_Impulses(np.array(W, float), np.array(n, float), float(mu),
                                      float(e), table))
        del self.entries[:-KEPT]
        return table
