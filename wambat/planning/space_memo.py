"""What one planner keeps between the state spaces of its cycles, reused for equal inputs only.

Consecutive camera frames plan at nearly the same batting time and the object's pose at t*
moves little, so parts of a state space (Sections 5, 6) recur bit for bit from one cycle to
the next:

- the contact samples (`boundary.contact_samples`): their angles, normals n̂ and r_o depend
  on the contact window and θ_o only, the contact c = o_o + r_o on the centre; kept samples
  serve a window and θ_o equal to the bit, c formed again from the new centre as that
  function forms it;
- the per-pose impulse table (`wambat.planning.impulse_table`: Stronge's impulse of
  Section 2 for each pose over the approach direction) depends on the poses' inverse inertia
  W (57) and normals n̂ alone, with μ and e (for the ball n̂ and r_o follow the window, not
  the centre); in the bench 53 of 61 paper-mode tables had the W and n̂ of an earlier
  cycle's. A kept table is returned only when W, n̂, μ and e are equal to those it was built
  from, element by element (`numpy.array_equal`).

Either way the result is what would be built: nothing found changes. `hits`, `lookups` and
`contact_hits` count what happened (`docs/planner.md`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from wambat.planning.boundary import Boundary, ContactSamples, contact_samples
from wambat.planning.impulse_table import ImpulseTable, build_impulse_table

__all__ = ["SpaceMemo"]

KEPT = 4   # impulse tables and contact samples kept (a cycle tries one or a few t*)


def _bits(x: float) -> tuple[float, float]:
    """A float with its sign (0.0 and −0.0 are different keys: cos, sin of them differ)."""
    return float(x), math.copysign(1.0, float(x))


@dataclass(frozen=True)
class _Contacts:
    boundary: Boundary
    geometry: Any
    key: tuple                # (count, θ_o bits, window start bits, window width bits)
    samples: ContactSamples   # built at some centre: angle, n̂, r_o reused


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
    contacts: list[_Contacts] = field(default_factory=list)
    contact_hits: int = 0

    def contact_samples(self, boundary: Boundary, geometry: Any, count: int,
                        centre: np.ndarray, theta: float,
                        window: tuple[float, float] | None = None) -> ContactSamples:
        """`boundary.contact_samples(...)` (same arguments): angle, n̂ and r_o of kept samples
        for the same boundary, geometry, count, θ_o and window (equal to the bit), c = centre
        + r_o as that function forms it; else new samples (kept)."""
        start, width = (0.0, 2 * math.pi) if window is None else window
        key = (int(count), _bits(theta), _bits(start), _bits(width))
        for k in reversed(self.contacts):
            if k.boundary is boundary and k.geometry is geometry and k.key == key:
                self.contact_hits += 1
                s = k.samples
                return ContactSamples(angle=s.angle, c=np.asarray(centre, float) + s.r_o,
                                      n=s.n, r_o=s.r_o)
        samples = contact_samples(boundary, geometry, count, centre, theta, window=window)
        self.contacts.append(_Contacts(boundary, geometry, key, samples))
        del self.contacts[:-KEPT]
        return samples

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
