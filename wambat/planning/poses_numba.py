"""The compiled twin of the planner's IK scan (numba, cache=True): (45)-(49) per contact sample.

`ik_candidates(model, c, normal_angle, ranges, offset)` gives, for each contact c (n, 2) [m]
with the polar angle φ (n,) [rad] of its normal, the four candidates of
`wambat.model.arm.ik.solve(..., side=None, ranges=ranges, offset=offset)` in its order
(front then back side, the + then − branch of (47)): the poses (n, 4, 2) [rad], the offsets
a (n, 4) [m] along t̂ and `valid` (n, 4) = the arccos of (45) exists, (44) and (49) hold.
The NumPy reference is `ik.solve` (about forty array passes per call); the tests compare both.
One loop over the contacts, a few dozen flops each.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from wambat.model.arm.ik import ARCCOS_SLACK
from wambat.model.arm.planar import ON_BAT_SLACK, PlanarModel

__all__ = ["ik_candidates"]

TWO_PI = 2.0 * math.pi


@njit(cache=True)
def _wrap_from(x, lo):
    """lo + (x − lo) mod 2π, as np.mod (the result has the divisor's sign)."""
    return lo + (x - lo) % TWO_PI


@njit(cache=True)
def _scan(cx, cy, normal_angle, mask, l1, l2, phi_b, l_b, offset, lo1, hi1, lo2, hi2,
          phi, a_out, valid):
    for i in range(cx.shape[0]):
        if not mask[i]:                  # not asked for: no candidate
            for col in range(4):
                phi[i, col, 0], phi[i, col, 1], a_out[i, col] = math.nan, math.nan, math.nan
                valid[i, col] = False
            continue
        ang = normal_angle[i]
        nx, ny = math.cos(ang), math.sin(ang)
        px, py = cx[i] - offset * nx, cy[i] - offset * ny              # the centre line
        col = 0
        for s in (1.0, -1.0):
            l2x, l2y = -s * math.sin(ang - phi_b), s * math.cos(ang - phi_b)     # eq. (46)
            arg = (nx * (px - l2 * l2x) + ny * (py - l2 * l2y)) / l1             # eq. (45)
            exists = abs(arg) <= 1.0 + ARCCOS_SLACK
            acos = math.acos(min(max(arg, -1.0), 1.0)) if exists else math.nan
            for b in (1.0, -1.0):
                phi1 = ang + b * acos                                           # eq. (47)
                phi2 = ang + s * math.pi / 2 - phi1 - phi_b                     # eq. (48)
                phi1, phi2 = _wrap_from(phi1, lo1), _wrap_from(phi2, lo2)
                in_range = lo1 <= phi1 <= hi1 and lo2 <= phi2 <= hi2           # eq. (49)
                ok = False
                a = math.nan
                if exists:
                    psi = phi1 + phi2 + phi_b
                    ex = l1 * math.cos(phi1) + l2 * math.cos(phi1 + phi2)     # link 2's end
                    ey = l1 * math.sin(phi1) + l2 * math.sin(phi1 + phi2)
                    a = -s * (math.cos(psi) * (px - ex) + math.sin(psi) * (py - ey))  # t̂ᵀ(c − e)
                    u = -s * a                                                  # eq. (44)
                    ok = in_range and u > 0.0 and u <= l_b + ON_BAT_SLACK
                phi[i, col, 0], phi[i, col, 1] = phi1, phi2
                a_out[i, col] = a
                valid[i, col] = ok
                col += 1


def ik_candidates(model: PlanarModel, c: np.ndarray, normal_angle: np.ndarray,
                  ranges: tuple[tuple[float, float], tuple[float, float]], offset: float,
                  mask: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(phi (n, 4, 2) [rad], a (n, 4) [m], valid (n, 4)) for contacts c (n, 2) [m] with normal
    angles (n,) [rad], joint ranges (Φ1, Φ2) [rad] and the face offset [m] (see module);
    `mask` (n,): solve only these contacts (the others: NaN, not valid)."""
    c = np.ascontiguousarray(c, dtype=float)
    angle = np.ascontiguousarray(normal_angle, dtype=float)
    n = angle.shape[0]
    mask = np.ones(n, np.bool_) if mask is None else np.ascontiguousarray(mask, np.bool_)
    phi, a, valid = np.empty((n, 4, 2)), np.empty((n, 4)), np.empty((n, 4), np.bool_)
    _scan(np.ascontiguousarray(c[:, 0]), np.ascontiguousarray(c[:, 1]), angle, mask,
          float(model.l1), float(model.l2), float(model.phi_b), float(model.l_b),
          float(offset), float(ranges[0][0]), float(ranges[0][1]), float(ranges[1][0]),
          float(ranges[1][1]), phi, a, valid)
    return phi, a, valid
