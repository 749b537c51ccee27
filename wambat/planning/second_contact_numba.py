"""The second-contact screen's gaps compiled (numba, cache=True): `gaps(phi, arm, cores,
counts, radii, position, angle)` is `second_contact.board_corners` followed by
`second_contact.gaps` (the NumPy reference, which the tests compare with it) in scalar loops
per sample: the bat board's corners at φ (N, 2), each piece's core rotated by θ_o and moved
to the centre, the closest vertex–edge pair when apart, minus the separating-axis overlap
when they overlap, less the piece's radius; the smallest over the pieces (N,) [m].

Pieces are packed: `cores` (P, 4, 2) body-frame vertices [m] (the first `counts[p]` used:
1 point, 2 segment, 3-4 polygon), `radii` (P,) [m]; `arm` = (l1, l2, φ_b, l_b, h) [m, rad].
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["gaps", "pack"]


def pack(pieces) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(cores (P, 4, 2), counts (P,), radii (P,)) of `second_contact.Piece`s."""
    cores = np.zeros((len(pieces), 4, 2))
    counts = np.zeros(len(pieces), np.int64)
    radii = np.zeros(len(pieces))
    for i, p in enumerate(pieces):
        cores[i, :p.core.shape[0]] = p.core
        counts[i], radii[i] = p.core.shape[0], p.radius
    return cores, counts, radii


@njit(cache=True)
def _point_segment(px, py, ax, ay, bx, by):
    dx, dy = bx - ax, by - ay
    dd = max(dx * dx + dy * dy, 1e-300)
    u = min(max(((px - ax) * dx + (py - ay) * dy) / dd, 0.0), 1.0)
    qx, qy = px - ax - u * dx, py - ay - u * dy
    return math.sqrt(qx * qx + qy * qy)


@njit(cache=True)
def _edge_count(n):
    return 0 if n == 1 else (1 if n == 2 else n)


@njit(cache=True)
def _separated(A, na, B, nb):
    """Closest vertex-edge distance of convex polygons A (na,2), B (nb,2) (either may be a
    point or a segment)."""
    best = math.inf
    for first in range(2):
        P, npv, Q, nq = (A, na, B, nb) if first == 0 else (B, nb, A, na)
        for e in range(_edge_count(nq)):
            j = (e + 1) % nq
            for v in range(npv):
                d = _point_segment(P[v, 0], P[v, 1], Q[e, 0], Q[e, 1], Q[j, 0], Q[j, 1])
                best = min(best, d)
    return best


@njit(cache=True)
def _overlap(A, na, B, nb):
    """The separating-axis overlap over both polygons' edge normals (> 0: intersecting)."""
    over = math.inf
    for first in range(2):
        Q, nq = (A, na) if first == 0 else (B, nb)
        for e in range(_edge_count(nq)):
            j = (e + 1) % nq
            ex, ey = Q[j, 0] - Q[e, 0], Q[j, 1] - Q[e, 1]
            norm = max(math.sqrt(ex * ex + ey * ey), 1e-300)
            nx, ny = -ey / norm, ex / norm
            lo_a, hi_a, lo_b, hi_b = math.inf, -math.inf, math.inf, -math.inf
            for v in range(na):
                x = A[v, 0] * nx + A[v, 1] * ny
                lo_a, hi_a = min(lo_a, x), max(hi_a, x)
            for v in range(nb):
                x = B[v, 0] * nx + B[v, 1] * ny
                lo_b, hi_b = min(lo_b, x), max(hi_b, x)
            over = min(over, min(hi_a, hi_b) - max(lo_a, lo_b))
    return over


@njit(cache=True)
def gaps(phi, arm, cores, counts, radii, position, angle):
    l1, l2, phi_b, l_b, h = arm[0], arm[1], arm[2], arm[3], arm[4]
    n = phi.shape[0]
    out = np.empty(n)
    B = np.empty((4, 2))
    C = np.empty((4, 2))
    for i in range(n):
        p1, p12 = phi[i, 0], phi[i, 0] + phi[i, 1]
        mx = l1 * math.cos(p1) + l2 * math.cos(p12)
        my = l1 * math.sin(p1) + l2 * math.sin(p12)
        psi = p12 + phi_b
        bx, by = math.cos(psi), math.sin(psi)
        nx, ny = math.sin(psi), -math.cos(psi)
        B[0, 0], B[0, 1] = mx + h * nx, my + h * ny
        B[1, 0], B[1, 1] = mx + l_b * bx + h * nx, my + l_b * by + h * ny
        B[2, 0], B[2, 1] = mx + l_b * bx - h * nx, my + l_b * by - h * ny
        B[3, 0], B[3, 1] = mx - h * nx, my - h * ny
        c, s = math.cos(angle[i]), math.sin(angle[i])
        best = math.inf
        for p in range(counts.shape[0]):
            k = counts[p]
            for v in range(k):
                x, y = cores[p, v, 0], cores[p, v, 1]
                C[v, 0] = c * x - s * y + position[i, 0]
                C[v, 1] = s * x + c * y + position[i, 1]
            over = _overlap(B, 4, C, k)
            g = -over if over > 0.0 else _separated(B, 4, C, k)
            best = min(best, g - radii[p])
        out[i] = best
    return out
