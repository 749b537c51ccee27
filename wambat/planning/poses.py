"""Feasible arm poses for batting at t* (Section 4): contact samples → (φ1, φ2) by (47)-(48).

For each discretized s the contact c and normal n̂ (`wambat.planning.boundary`) give up to four
poses through the closed-form IK `wambat.model.arm.ik.solve` (eqs. (45)-(48)), one per bat
side and arccos branch; a pose is kept when it exists, (44) holds (c on the bat's face, not
its extension) and (49) holds (both angles in the planner's Φ1, Φ2). Footnote 7 (cos φ > 0
for an object flying in from the right towards a target on the right) prunes the rest.

Poses of one (side, branch) at consecutive s form the curve segments of Fig. 8(b); Section 6
tracks the region along one segment at a time.

The candidates come from the compiled scan `poses_numba.ik_candidates` when numba is
installed (`compiled=False`: the NumPy reference `ik.solve`; the tests compare both).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from wambat.model.arm import Arm
from wambat.model.arm.ik import BRANCHES, solve
from wambat.planning.boundary import Boundary, ContactSamples, contact_samples

__all__ = ["FeasiblePoses", "feasible_angles", "feasible_poses", "feasible_window",
           "joint_ranges", "scan_angles", "scan_window"]

SIDES = np.array([1, 1, -1, -1])                       # ik.solve's columns: side-major,
BRANCH_SIGNS = np.array(BRANCHES * 2)                  # the + then − branch of (47)


def joint_ranges(arm: Arm, limits: str = "wam") -> tuple[tuple[float, float], tuple[float, float]]:
    """Φ1, Φ2 [rad] a plan may use: the paper's ranges of the arm's configuration (Fig. 7(b)),
    intersected with the WAM's own joint stops unless `limits` is "paper"."""
    paper = (tuple(arm.limits[0].angle), tuple(arm.limits[1].angle))
    if limits == "paper":
        return paper  # type: ignore[return-value]
    wam = arm.wam_ranges()
    return tuple((max(p[0], w[0]), min(p[1], w[1])) for p, w in zip(paper, wam, strict=True)
                 )  # type: ignore[return-value]


@dataclass(frozen=True)
class FeasiblePoses:
    """m feasible poses and the segments they form.

    s (m,) [rad] body-frame normal angle of the contact sample; phi (m, 2) [rad];
    side (m,) ±1; branch (m,) ±1 (the sign before cos⁻¹ in (47));
    a (m,) [m] offset along t̂ (42); c, n, r_o (m, 2) contact, normal into the object, c − o_o;
    segments: index arrays into the m poses, each one (side, branch) at consecutive s.
    """

    s: np.ndarray
    phi: np.ndarray
    side: np.ndarray
    branch: np.ndarray
    a: np.ndarray
    c: np.ndarray
    n: np.ndarray
    r_o: np.ndarray
    segments: tuple[np.ndarray, ...]

    @property
    def count(self) -> int:
        return int(self.s.shape[0])


def _runs(mask: np.ndarray) -> list[np.ndarray]:
    """Maximal runs of True in a circular mask, as index arrays in traversal order."""
    n = mask.shape[0]
    if mask.all():
        return [np.arange(n)]
    if not mask.any():
        return []
    start = int(np.argmin(mask))           # begin the scan at a False entry
    order = (np.arange(n) + start) % n
    runs, current = [], []
    for i in order:
        if mask[i]:
            current.append(i)
        elif current:
            runs.append(np.array(current))
            current = []
    if current:
        runs.append(np.array(current))
    return runs


def _candidates(arm: Arm, contacts: ContactSamples,
                ranges: tuple[tuple[float, float], tuple[float, float]], compiled: bool
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(phi (n, 4, 2), a (n, 4), keep (n, 4), side (4,), branch (4,)) of the IK (45)-(49) with
    (44), (49) and footnote 7 (n_x > 0) for every contact sample."""
    normal_angle = np.arctan2(contacts.n[:, 1], contacts.n[:, 0])        # polar angle φ of n̂
    front = contacts.n[:, 0] > 0.0                                      # footnote 7
    impl = _compiled() if compiled else None
    if impl is None:
        ik = solve(arm.planar, contacts.c, normal_angle, side=None, ranges=ranges,
                   offset=arm.face_offset)                              # eqs. (45)-(49)
        phi, a, valid, side, branch = ik.phi, ik.a, ik.valid, ik.side, ik.branch
    else:
        phi, a, valid = impl.ik_candidates(arm.planar, contacts.c, normal_angle, ranges,
                                           arm.face_offset, mask=front)
        side, branch = SIDES, BRANCH_SIGNS
    return phi, a, valid & front[:, None], side, branch


def _compiled():
    """`poses_numba` when numba is installed, else None (the NumPy reference is used)."""
    try:
        from wambat.planning import poses_numba
    except ImportError:  # pragma: no cover - numba is a dependency
        return None
    return poses_numba


def feasible_angles(arm: Arm, contacts: ContactSamples,
                    ranges: tuple[tuple[float, float], tuple[float, float]],
                    compiled: bool = True) -> np.ndarray:
    """The body-frame normal angles (k,) [rad] of the samples with a feasible pose (the scan
    that finds the feasible stretch: no poses, no segments)."""
    _, _, keep, _, _ = _candidates(arm, contacts, ranges, compiled)
    return contacts.angle[keep.any(axis=1)]


def scan_angles(arm: Arm, boundary: Boundary, geometry: Any, count: int, centre: np.ndarray,
                theta: float, ranges: tuple[tuple[float, float], tuple[float, float]],
                compiled: bool = True) -> np.ndarray:
    """`feasible_angles` of `count` contact samples over the whole boundary posed at centre
    (2,) [m], rotation θ [rad]: in one compiled call when numba is installed
    (`poses_numba.scan_feasible_angles`; compiled=False: `boundary.contact_samples` and the
    reference IK)."""
    impl = _compiled() if compiled else None
    if impl is None:
        return feasible_angles(arm, contact_samples(boundary, geometry, count, centre, theta),
                               ranges, compiled)
    return impl.scan_feasible_angles(boundary.shape, geometry, count, centre, theta,
                                     arm.planar, ranges, arm.face_offset)


def feasible_window(s: np.ndarray, length: float, ds: float) -> tuple[float, float]:
    """The shortest arc [start, start + width] of the circular s axis holding every s, widened
    by one scan step ds on each side (the feasible stretch lies within)."""
    u = np.sort(np.mod(s, length))
    gaps = np.diff(np.concatenate([u, u[:1] + length]))
    k = int(np.argmax(gaps))                      # the largest gap is outside the window
    start = float(u[(k + 1) % u.size])
    width = float(length - gaps[k])
    return start - ds, min(width + 2 * ds, length)


def scan_window(arm: Arm, boundary: Boundary, geometry: Any, count: int, centre: np.ndarray,
                theta: float, ranges: tuple[tuple[float, float], tuple[float, float]],
                compiled: bool = True) -> tuple[float, float] | None:
    """The window (start, width) [rad] of body-frame normal angle holding the feasible
    stretch: `feasible_window` of `scan_angles(...)` (same arguments) with ds = 2π/count,
    None when no sample has a feasible pose. Compiled, only the flags outside the stretch
    are computed (`poses_numba.scan_window`: the same window); compiled=False: the
    reference."""
    impl = _compiled() if compiled else None
    if impl is None:
        s = scan_angles(arm, boundary, geometry, count, centre, theta, ranges, compiled)
        return feasible_window(s, 2 * math.pi, 2 * math.pi / count) if s.size else None
    return impl.scan_window(boundary.shape, geometry, count, centre, theta, arm.planar,
                            ranges, arm.face_offset)


def feasible_poses(arm: Arm, contacts: ContactSamples,
                   ranges: tuple[tuple[float, float], tuple[float, float]],
                   compiled: bool = True) -> FeasiblePoses:
    """The feasible poses for the contact samples (Section 4.3) and their segments: when
    numba is installed the IK candidates, their column-major order, the segments and the
    gathered arrays by `poses_numba.pose_arrays` (NumPy's arctan2 gives the normals' polar
    angles to it, as to the reference); compiled=False: `ik.solve`, NumPy and `_runs`, the
    reference."""
    impl = _compiled() if compiled else None
    if impl is not None:       # candidates, order, segments and the gathered arrays compiled
        normal_angle = np.arctan2(contacts.n[:, 1], contacts.n[:, 0])    # polar angle φ of n̂
        (s, phi, side, branch, a, c, n, r_o), segments = impl.pose_arrays(
            arm.planar, contacts.angle, contacts.c, contacts.n, contacts.r_o, normal_angle,
            ranges, arm.face_offset)
        return FeasiblePoses(s=s, phi=phi, side=side, branch=branch, a=a, c=c, n=n, r_o=r_o,
                             segments=segments)
    phi, a, keep, side, branch = _candidates(arm, contacts, ranges, compiled)   # (n, 4)
    index = np.full(keep.shape, -1)
    rows, cols = np.nonzero(keep)
    order = np.lexsort((rows, cols))                                    # column-major
    rows, cols = rows[order], cols[order]
    index[rows, cols] = np.arange(rows.shape[0])
    segments = tuple(index[run, k] for k in range(keep.shape[1]) for run in _runs(keep[:, k]))
    return FeasiblePoses(
        s=contacts.angle[rows], phi=phi[rows, cols], side=side[cols], branch=branch[cols],
        a=a[rows, cols], c=contacts.c[rows], n=contacts.n[rows], r_o=contacts.r_o[rows],
        segments=segments)
