"""Stronge's impulse per pose tabulated over the approach direction: every cell's impact by lookup.

For a fixed contact (W, n̂, μ, e) the total impulse of Section 2 is positively homogeneous of
degree one in the pre-impact contact velocity v⁻ (every phase boundary I_nc, I_ns, I_nr
scales with ‖v⁻‖, the contact mode depends on the direction only), so
I(v⁻) = ‖v⁻‖ Î(θ), θ the direction of v⁻ in the contact frame (t̂, n̂), approaching
(v_n⁻ < 0) for θ ∈ (−π, 0). One batched `solve_batch` of `DIRECTIONS` unit approach
velocities per pose gives Î(θ); a cell's impulse is then ‖v⁻‖ times the linear
interpolation of Î (zero at the grazing ends) — an O(Δθ²) error on smooth stretches, O(Δθ)
next to a change of contact mode. Region mode uses it for its cells' sign tests; the chosen
state is solved again with the exact impact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wambat.model.impact import solve_batch

__all__ = ["DIRECTIONS", "ImpulseTable", "build_impulse_table"]

DIRECTIONS = 64   # approach directions per pose over (−π, 0)


@dataclass(frozen=True)
class ImpulseTable:
    """Î (m, D, 2) [N s per m/s] at θ_j = −π + j π / (D − 1) in each pose's contact frame
    (zero at the grazing ends θ = −π, 0, the limit of an impact that does not happen)."""

    unit_impulse: np.ndarray
    n: np.ndarray          # (m, 2) normals into the object
    t: np.ndarray          # (m, 2) tangents, t̂ × n̂ = 1

    def impulse(self, pose: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(impulse (K, 2) [N s], valid (K,)) for contact velocities v (K, 2) at `pose` (K,)."""
        vn = np.sum(self.n[pose] * v, axis=-1)
        vt = np.sum(self.t[pose] * v, axis=-1)
        speed = np.sqrt(vn * vn + vt * vt)             # ‖v⁻‖, as in `cells`
        theta = np.arctan2(vn, vt)                                     # (−π, 0) approaching
        D = self.unit_impulse.shape[1]
        x = np.clip((theta + math.pi) * (D - 1) / math.pi, 0.0, D - 1.0)
        i0 = np.minimum(np.floor(x).astype(int), D - 2)
        f = (x - i0)[:, None]
        T = self.unit_impulse
        unit = (1 - f) * T[pose, i0] + f * T[pose, i0 + 1]                # (K, 2)
        return speed[:, None] * unit, vn < 0.0


def build_impulse_table(W: np.ndarray, n: np.ndarray, mu: float, e: float,
                        compiled: bool = True) -> ImpulseTable:
    """The table for m contacts: W (m, 2, 2), n (m, 2) into the object, μ, e (the impulses by
    the compiled `impact_numba.unit_impulses` when numba is installed, else `solve_batch`)."""
    m = n.shape[0]
    t = np.stack([n[:, 1], -n[:, 0]], axis=-1)                         # t̂ × n̂ = 1
    theta = -math.pi + np.arange(DIRECTIONS) * math.pi / (DIRECTIONS - 1)
    impl = _compiled() if compiled else None
    if impl is not None:
        unit = impl.unit_impulses(W, n, t, theta, mu, e)
    else:
        c, s = np.cos(theta), np.sin(theta)
        v = c[None, :, None] * t[:, None, :] + s[None, :, None] * n[:, None, :]   # (m, D, 2)
        Wb = np.broadcast_to(W[:, None], (m, DIRECTIONS, 2, 2))
        nb = np.broadcast_to(n[:, None], (m, DIRECTIONS, 2))
        hit = solve_batch(Wb.reshape(-1, 2, 2), nb.reshape(-1, 2), v.reshape(-1, 2), mu, e)
        unit = np.where(hit.valid[:, None], hit.impulse, np.nan).reshape(m, DIRECTIONS, 2)
    unit[:, [0, -1]] = 0.0                     # grazing: v_n⁻ = 0, no impulse
    return ImpulseTable(unit_impulse=unit, n=n.copy(), t=t)


def _compiled():
    """`impact_numba` when numba is installed, else None."""
    try:
        from wambat.planning import impact_numba
    except ImportError:  # pragma: no cover - numba is a dependency
        return None
    return impact_numba
