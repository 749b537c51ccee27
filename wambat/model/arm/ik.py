"""Closed-form inverse kinematics of the batting arm: Section 4.2, eqs. (43)-(49).

For a contact point c on the bat, the polar angle φ of the contact normal n̂ and the bat's
side, (46) fixes link 2's direction, (45)/(47) gives two values of φ1 (the two branches of
arccos), and (48) gives φ2. Each candidate is flagged for the existence of the arccos,
for (44) (the point lies on the bat, not on its extension) and for (49) (joint ranges).
With both sides requested there are up to four candidates. Vectorized over contacts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wambat.errors import InputError
from wambat.model.arm.planar import PlanarModel, check_side, contact_offset, on_bat
from wambat.validate import batch_size, finite, finite_array, interval

__all__ = ["IKSolutions", "solve"]

ARCCOS_SLACK = 1e-12  # |argument| up to 1 + this is a tangent solution, not "no solution"
BRANCHES = (1.0, -1.0)  # the "±" in front of cos⁻¹ in (47)


@dataclass(frozen=True)
class IKSolutions:
    """Candidates (..., K) for K = 2 per requested side, ordered side-major, branch + then -.

    `phi` is NaN where `exists` is False. Angles are wrapped into [Φ_k min, Φ_k min + 2π)
    when ranges are given (so an in-range representative is found if one exists), else
    into [-π, π).
    """

    phi: np.ndarray        # (..., K, 2) [rad] candidate (φ1, φ2)
    side: np.ndarray       # (K,) +1 front, -1 back
    branch: np.ndarray     # (K,) +1 / -1: the sign before cos⁻¹ in (47)
    a: np.ndarray          # (..., K) [m] signed offset of c along t̂ (NaN if not exists)
    exists: np.ndarray     # (..., K) the arccos argument of (47) lies in [-1, 1]
    on_bat: np.ndarray     # (..., K) eq. (44)
    in_range: np.ndarray   # (..., K) eq. (49)

    @property
    def valid(self) -> np.ndarray:
        """(..., K) feasible poses: exist, contact on the bat (44) and within ranges (49)."""
        return self.exists & self.on_bat & self.in_range


def _wrap_from(x: np.ndarray, lo: float) -> np.ndarray:
    return lo + np.mod(x - lo, 2.0 * math.pi)


def solve(model: PlanarModel, c: np.ndarray, phi: np.ndarray, side: object = None,
          ranges: tuple[tuple[float, float], tuple[float, float]] | None = None,
          offset: float = 0.0) -> IKSolutions:
    """Arm poses placing the bat at contact point c (..., 2) [m] with normal angle phi (...) [rad].

    side: +1 (front), -1 (back) or None for both (K = 4). ranges: (Φ1, Φ2) for (49); None
    flags every candidate in range. offset: c lies `offset` [m] along n̂ from the bat's
    centre line (the arm's `face_offset` for a point on a face).
    """
    c = finite_array("c", c, shape=(2,))
    phi = finite_array("phi", phi)
    offset = finite("offset", offset)
    sides = (1, -1) if side is None else tuple(int(s) for s in np.atleast_1d(check_side(side)))
    if len(sides) != len(set(sides)):
        raise InputError(f"side = {side!r} must be +1, -1 or None")
    if ranges is not None:
        ranges = (interval("ranges[0]", ranges[0]), interval("ranges[1]", ranges[1]))
    try:
        batch = np.broadcast_shapes(c.shape[:-1], phi.shape)
    except ValueError as err:
        raise InputError(f"the batch shapes of c {c.shape} and phi {phi.shape} do not "
                         "broadcast") from err
    batch_size("the contact batch", math.prod(batch) * len(sides) * len(BRANCHES))
    c, phi = np.broadcast_to(c, batch + (2,)), np.broadcast_to(phi, batch)

    n_hat = np.stack([np.cos(phi), np.sin(phi)], axis=-1)
    c_line = c - offset * n_hat  # the point on the centre line
    out: dict[str, list[np.ndarray]] = {k: [] for k in ("phi", "a", "exists", "on_bat",
                                                         "in_range")}
    side_col: list[int] = []
    branch_col: list[float] = []
    for s in sides:
        # eq. (46): l̂2 = (∓ sin(φ - φ_b), ± cos(φ - φ_b))
        l2_hat = s * np.stack([-np.sin(phi - model.phi_b), np.cos(phi - model.phi_b)], axis=-1)
        arg = np.sum(n_hat * (c_line - model.l2 * l2_hat), axis=-1) / model.l1  # eq. (45)
        exists = np.abs(arg) <= 1.0 + ARCCOS_SLACK
        acos = np.arccos(np.clip(np.where(exists, arg, np.nan), -1.0, 1.0))
        for b in BRANCHES:
            phi1 = phi + b * acos                              # eq. (47)
            phi2 = phi + s * math.pi / 2 - phi1 - model.phi_b  # eq. (48)
            if ranges is not None:
                phi1, phi2 = _wrap_from(phi1, ranges[0][0]), _wrap_from(phi2, ranges[1][0])
                in_range = ((phi1 >= ranges[0][0]) & (phi1 <= ranges[0][1])
                            & (phi2 >= ranges[1][0]) & (phi2 <= ranges[1][1]))  # eq. (49)
            else:
                phi1, phi2 = np.remainder(phi1 + math.pi, 2 * math.pi) - math.pi, \
                    np.remainder(phi2 + math.pi, 2 * math.pi) - math.pi
                in_range = exists.copy()
            pose = np.stack([phi1, phi2], axis=-1)
            a = np.where(exists, contact_offset(model, np.nan_to_num(pose), c_line, s), np.nan)
            out["phi"].append(pose)
            out["a"].append(a)
            out["exists"].append(exists)
            out["on_bat"].append(exists & on_bat(model, np.nan_to_num(a), s))  # eq. (44)
            out["in_range"].append(exists & in_range)
            side_col.append(s)
            branch_col.append(b)
    return IKSolutions(
        phi=np.stack(out["phi"], axis=-2), side=np.array(side_col), branch=np.array(branch_col),
        a=np.stack(out["a"], axis=-1), exists=np.stack(out["exists"], axis=-1),
        on_bat=np.stack(out["on_bat"], axis=-1), in_range=np.stack(out["in_range"], axis=-1))
