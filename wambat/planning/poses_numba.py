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

__all__ = ["SHAPES", "ik_candidates", "pose_arrays", "scan_feasible_angles", "scan_window",
           "select_poses"]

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


SHAPES = {"ball": 0, "dumbbell": 1, "square": 2}   # `support`'s closed forms below


@njit(cache=True)
def _sign(x):
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


@njit(cache=True, inline="always")
def _any_pose(cx, cy, ang, l1, l2, phi_b, l_b, offset, lo1, hi1, lo2, hi2):
    """Whether contact (cx, cy) with normal angle `ang` has a candidate of `_scan` with (44)
    and (49): `_scan`'s expressions in its order, stopping at the first candidate that passes
    and skipping (44)'s terms where (49) fails already (the same flags, fewer operations)."""
    nx, ny = math.cos(ang), math.sin(ang)
    px, py = cx - offset * nx, cy - offset * ny                         # the centre line
    for s in (1.0, -1.0):
        l2x, l2y = -s * math.sin(ang - phi_b), s * math.cos(ang - phi_b)   # eq. (46)
        arg = (nx * (px - l2 * l2x) + ny * (py - l2 * l2y)) / l1           # eq. (45)
        if not abs(arg) <= 1.0 + ARCCOS_SLACK:
            continue
        acos = math.acos(min(max(arg, -1.0), 1.0))
        for b in (1.0, -1.0):
            phi1 = ang + b * acos                                         # eq. (47)
            phi2 = ang + s * math.pi / 2 - phi1 - phi_b                   # eq. (48)
            phi1, phi2 = _wrap_from(phi1, lo1), _wrap_from(phi2, lo2)
            if not (lo1 <= phi1 <= hi1 and lo2 <= phi2 <= hi2):          # eq. (49)
                continue
            psi = phi1 + phi2 + phi_b
            ex = l1 * math.cos(phi1) + l2 * math.cos(phi1 + phi2)       # link 2's end
            ey = l1 * math.sin(phi1) + l2 * math.sin(phi1 + phi2)
            a = -s * (math.cos(psi) * (px - ex) + math.sin(psi) * (py - ey))    # t̂ᵀ(c − e)
            u = -s * a                                                    # eq. (44)
            if u > 0.0 and u <= l_b + ON_BAT_SLACK:
                return True
    return False


# `_rejects`' margins, far above the ~1e-12 by which its closed forms can differ from
# `_any_pose`'s floats (acos's slope is below 1e3 where |arg| < 1 − CERT_ARG)
CERT_ARG = 1e-6      # on (45)'s argument, and |arg| ≥ 1 − this goes to the exact test
CERT_ANGLE = 1e-6    # [rad] on (49)
CERT_OFFSET = 1e-6   # [m] on (44)


@njit(cache=True, inline="always")
def _outside(x, lo, hi):
    """x wrapped from lo (as `_wrap_from`, to rounding: x − 2π ⌊(x − lo)/2π⌋) lies outside
    [lo, hi] by more than CERT_ANGLE on both sides of the circle (away from the wrap point
    too)."""
    w = x - TWO_PI * math.floor((x - lo) / TWO_PI)
    return w > hi + CERT_ANGLE and w < lo + TWO_PI - CERT_ANGLE


@njit(cache=True, inline="always")
def _rejects(cx, cy, nx, ny, ang, l1, l2, phi_b, sb, cb, l_b, offset, lo1, hi1, lo2, hi2):
    """True only when no candidate of `_any_pose` for contact (cx, cy) with normal (nx, ny)
    can pass, shown with margins by closed forms without its trig: n̂ᵀ l̂2 = s sin φ_b in
    (45); cos φ1, sin φ1 from arg and √(1 − arg²) by (47); ψ = ang + sπ/2 so cos ψ = −s n_y,
    sin ψ = s n_x, φ1 + φ2 = ψ − φ_b by (48); then (49) and the offset u of (44). ang: the
    normal's polar angle up to a multiple of 2π (the wrap absorbs it); sb, cb = sin φ_b,
    cos φ_b. False: undecided (`_any_pose` decides)."""
    px, py = cx - offset * nx, cy - offset * ny
    base = nx * px + ny * py
    for s in (1.0, -1.0):
        arg = (base - l2 * s * sb) / l1                                  # eq. (45)
        if abs(arg) > 1.0 + ARCCOS_SLACK + CERT_ARG:
            continue                                                    # no arccos
        if not abs(arg) < 1.0 - CERT_ARG:
            return False                                                # acos steep here
        acos = math.acos(arg)
        w = math.sqrt((1.0 - arg) * (1.0 + arg))                       # sin of acos(arg)
        cp, sp = -s * ny, s * nx                                        # cos ψ, sin ψ
        c12, s12 = cp * cb + sp * sb, sp * cb - cp * sb                 # of φ1 + φ2
        for b in (1.0, -1.0):
            phi1 = ang + b * acos                                       # eq. (47)
            phi2 = ang + s * math.pi / 2 - phi1 - phi_b                 # eq. (48)
            if _outside(phi1, lo1, hi1) or _outside(phi2, lo2, hi2):   # eq. (49)
                continue
            ex = l1 * (nx * arg - b * ny * w) + l2 * c12                # link 2's end
            ey = l1 * (ny * arg + b * nx * w) + l2 * s12
            u = cp * (px - ex) + sp * (py - ey)                         # eq. (44): −s a
            if u > -CERT_OFFSET and u <= l_b + ON_BAT_SLACK + CERT_OFFSET:
                return False
    return True


@njit(cache=True, inline="always")
def _sample_flag(kind, r, d, count, start, width, px, py, c, s, theta, l1, l2, phi_b, sb,
                 cb, l_b, offset, lo1, hi1, lo2, hi2, j, certify=True):
    """(angle, feasible) of sample j of `_scan_contacts` (`boundary.contact_samples`' angle;
    feasible: a pose with (44), (49) and footnote 7's n_x > 0; c, s = cos θ, sin θ; sb,
    cb = sin φ_b, cos φ_b). With
    `certify`, `_rejects` first: most samples fail (44) far from the bat's face, and it
    decides them without `_any_pose`'s trig (the same flag)."""
    a = (start + (j + 0.5) * width / count) % TWO_PI
    nx = math.cos(a + theta)
    if not nx > 0.0:                                   # footnote 7: not posed
        return a, False
    ny = math.sin(a + theta)
    ux, uy = -math.cos(a), -math.sin(a)                # outward: the support's direction
    if kind == 0:                                      # ball: γ = r u
        gx, gy = r * ux, r * uy
    elif kind == 1:                                    # dumbbell: the nearer ball's circle
        gx, gy = d * _sign(ux) + r * ux, r * uy
    else:                                              # square: the extreme corner
        gx, gy = d * _sign(ux), d * _sign(uy)
    cx, cy = px + (gx * c - gy * s), py + (gx * s + gy * c)           # o + R(θ) γ
    if certify and _rejects(cx, cy, nx, ny, a + theta, l1, l2, phi_b, sb, cb, l_b, offset,
                            lo1, hi1, lo2, hi2):
        return a, False
    return a, _any_pose(cx, cy, math.atan2(ny, nx), l1, l2, phi_b, l_b, offset, lo1, hi1,
                        lo2, hi2)


@njit(cache=True)
def _scan_contacts(kind, r, d, count, start, width, px, py, theta, l1, l2, phi_b, l_b,
                   offset, lo1, hi1, lo2, hi2, feasible, certify=True):
    """`boundary.contact_samples` (count samples of the window) and `_scan` fused: feasible
    (count,) = the sample has a pose with (44), (49) and footnote 7's n_x > 0. A sample
    footnote 7 rejects is not posed (`_scan` gives it no candidate either). certify=False:
    `_any_pose` decides every sample (the test of `_rejects`)."""
    angle = np.empty(count)
    c, s = math.cos(theta), math.sin(theta)
    sb, cb = math.sin(phi_b), math.cos(phi_b)
    for j in range(count):
        angle[j], feasible[j] = _sample_flag(kind, r, d, count, start, width, px, py, c, s,
                                             theta, l1, l2, phi_b, sb, cb, l_b, offset, lo1,
                                             hi1, lo2, hi2, j, certify)
    return angle


@njit(cache=True)
def _scan_window(kind, r, d, count, px, py, theta, l1, l2, phi_b, l_b, offset, lo1, hi1,
                 lo2, hi2, outside, out):
    """`poses.feasible_window` of `_scan_contacts`' feasible angles over the whole circle,
    without the flags inside the feasible stretch: from a sample footnote 7 rejects, the
    first feasible sample forwards (F) and backwards (L) end the stretch. When the gap from
    L round to F holds more than half of the samples (footnote 7 rejects about half, all in
    it), it is the largest gap of the feasible angles, and the window [angle F, angle L] is
    the reference's, its floats formed as that function forms them. Otherwise every flag is
    computed and the gaps compared as there (always when `outside` is False: the test of
    this path). out = (start, width); returns the count of flags computed (0: no feasible
    sample)."""
    c, s = math.cos(theta), math.sin(theta)
    sb, cb = math.sin(phi_b), math.cos(phi_b)
    flags = np.zeros(count, np.bool_)
    angle = np.empty(count)
    for j in range(count):
        angle[j] = (0.0 + (j + 0.5) * TWO_PI / count) % TWO_PI
    back = -1
    guess = int(((math.pi - theta) % TWO_PI) / TWO_PI * count) % count   # n_x ≈ −1 there
    for i in range(count):
        j = (guess + i) % count
        if not math.cos(angle[j] + theta) > 0.0:
            back = j
            break
    first, last, evaluated = -1, -1, 0
    if back >= 0 and outside:
        for i in range(1, count):                     # forwards from the back
            j = (back + i) % count
            _, flags[j] = _sample_flag(kind, r, d, count, 0.0, TWO_PI, px, py, c, s, theta,
                                       l1, l2, phi_b, sb, cb, l_b, offset, lo1, hi1, lo2,
                                       hi2, j)
            evaluated += 1
            if flags[j]:
                first = j
                break
        if first < 0:
            return 0
        for i in range(1, count):                     # backwards from the back
            j = (back - i) % count
            if j == first:
                last = j
                break
            _, flags[j] = _sample_flag(kind, r, d, count, 0.0, TWO_PI, px, py, c, s, theta,
                                       l1, l2, phi_b, sb, cb, l_b, offset, lo1, hi1, lo2,
                                       hi2, j)
            evaluated += 1
            if flags[j]:
                last = j
                break
        gap = (first - last) % count                  # steps from L round to F (0: one)
        if gap == 0 or 2 * gap > count + 2:
            if first <= last:                        # the wrap-around gap of the sorted angles
                out[1] = TWO_PI - ((angle[first] + TWO_PI) - angle[last])
            else:
                out[1] = TWO_PI - (angle[first] - angle[last])
            out[0] = angle[first]
            return evaluated
    for j in range(count):                            # the general case: every flag
        _, flags[j] = _sample_flag(kind, r, d, count, 0.0, TWO_PI, px, py, c, s, theta, l1,
                                   l2, phi_b, sb, cb, l_b, offset, lo1, hi1, lo2, hi2, j)
    k = 0
    index = np.empty(count, np.int64)
    for j in range(count):
        if flags[j]:
            index[k] = j
            k += 1
    if k == 0:
        return 0
    best, best_k = -math.inf, -1
    for i in range(k):                                # np.argmax: the first largest gap
        g = (angle[index[i + 1]] if i + 1 < k else angle[index[0]] + TWO_PI) - angle[index[i]]
        if g > best:
            best, best_k = g, i
    out[0] = angle[index[(best_k + 1) % k]]
    out[1] = TWO_PI - best
    return count


def scan_feasible_angles(shape: str, geometry, count: int, centre: np.ndarray, theta: float,
                         model: PlanarModel,
                         ranges: tuple[tuple[float, float], tuple[float, float]],
                         offset: float, certify: bool = True) -> np.ndarray:
    """The body-frame normal angles (k,) [rad] of the `count` samples over the whole boundary
    that have a feasible pose: `poses.feasible_angles(arm, boundary.contact_samples(...))` in
    one compiled call (the support points of the ball, the dumbbell's stadium and the
    square's corners by their closed forms; `boundary.support`). certify=False: without
    `_rejects` (the same angles; its test)."""
    kind, r, d = _support_constants(shape, geometry)
    feasible = np.empty(int(count), np.bool_)
    angle = _scan_contacts(kind, r, d, int(count), 0.0, 2 * math.pi, float(centre[0]),
                           float(centre[1]), float(theta), float(model.l1), float(model.l2),
                           float(model.phi_b), float(model.l_b), float(offset),
                           float(ranges[0][0]), float(ranges[0][1]), float(ranges[1][0]),
                           float(ranges[1][1]), feasible, bool(certify))
    return angle[feasible]


def scan_window(shape: str, geometry, count: int, centre: np.ndarray, theta: float,
                model: PlanarModel, ranges: tuple[tuple[float, float], tuple[float, float]],
                offset: float, outside: bool = True) -> tuple[float, float] | None:
    """`poses.feasible_window` of `scan_feasible_angles(...)` (same arguments) in one
    compiled call that computes only the flags outside the feasible stretch
    (`_scan_window`; outside=False: every flag); None when no sample has a feasible pose."""
    kind, r, d = _support_constants(shape, geometry)
    out = np.zeros(2)
    n = _scan_window(kind, r, d, int(count), float(centre[0]), float(centre[1]),
                     float(theta), float(model.l1), float(model.l2), float(model.phi_b),
                     float(model.l_b), float(offset), float(ranges[0][0]),
                     float(ranges[0][1]), float(ranges[1][0]), float(ranges[1][1]),
                     bool(outside), out)
    if n == 0:
        return None
    ds = 2 * math.pi / count
    return float(out[0]) - ds, min(float(out[1]) + 2 * ds, 2 * math.pi)


def _support_constants(shape: str, geometry) -> tuple[int, float, float]:
    """(kind, r, d) of `_sample_flag`'s support closed forms for the object's shape."""
    from wambat.model.objects import dumbbell_ball_offset

    kind = SHAPES[shape]
    if kind == 0:
        return kind, float(geometry["diameter"]) / 2, 0.0
    if kind == 1:
        return kind, float(geometry["ball_diameter"]) / 2, float(dumbbell_ball_offset(geometry))
    return kind, 0.0, float(geometry["edge"]) / 2


@njit(cache=True)
def _select(keep, index, offsets):
    """The kept candidates (n, 4) in column-major order (index (m,) of their rows) and the
    segments: for each column, the maximal circular runs of kept rows, each in traversal
    order from the first row after a rejected one (`poses._runs`), as indices into the m
    poses in `index`'s order: segment k is seg[offsets[k]:offsets[k + 1]]. Returns (m, the
    number of segments, seg)."""
    n = keep.shape[0]
    number = np.full((n, 4), -1, np.int64)
    m = 0
    for col in range(4):
        for row in range(n):
            if keep[row, col]:
                number[row, col] = m
                index[m] = row * 4 + col
                m += 1
    seg = np.empty(m, np.int64)
    k, t = 0, 0
    offsets[0] = 0
    for col in range(4):
        start, every = -1, True
        for row in range(n):
            if not keep[row, col]:
                every = False
                if start < 0:
                    start = row                  # the first rejected row
        if every:
            for row in range(n):
                seg[t] = number[row, col]
                t += 1
            k += 1
            offsets[k] = t
            continue
        open_run = False
        for i in range(n):
            row = (start + i) % n
            if keep[row, col]:
                seg[t] = number[row, col]
                t += 1
                open_run = True
            elif open_run:
                k += 1
                offsets[k] = t
                open_run = False
        if open_run:
            k += 1
            offsets[k] = t
    return m, k, seg


@njit(cache=True)
def _gather(angle, c, n, r_o, phi, a, keep, index, m, s_out, phi_out, side_out, branch_out,
            a_out, c_out, n_out, r_out):
    """The kept candidates index[:m] (row * 4 + column) gathered into the poses' arrays."""
    for i in range(m):
        row, col = index[i] // 4, index[i] % 4
        s_out[i] = angle[row]
        phi_out[i, 0], phi_out[i, 1] = phi[row, col, 0], phi[row, col, 1]
        side_out[i] = 1 if col < 2 else -1                   # ik.solve's columns: side-major,
        branch_out[i] = 1.0 if col % 2 == 0 else -1.0        # the + then − branch of (47)
        a_out[i] = a[row, col]
        for k in range(2):
            c_out[i, k], n_out[i, k], r_out[i, k] = c[row, k], n[row, k], r_o[row, k]


def pose_arrays(model: PlanarModel, angle: np.ndarray, c: np.ndarray, n: np.ndarray,
                r_o: np.ndarray, normal_angle: np.ndarray,
                ranges: tuple[tuple[float, float], tuple[float, float]], offset: float
                ) -> tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...]]:
    """`poses.feasible_poses`' arrays for contact samples (angle (k,), c, n, r_o (k, 2)) with
    normal polar angles (k,) [rad]: the IK candidates (`ik_candidates`, footnote 7's n_x > 0
    as the mask), their column-major order and segments (`select_poses`) and the gathered
    (s, phi, side, branch, a, c, n, r_o) of the m poses, in three compiled calls and no
    NumPy indexing; returns (those eight arrays, the segments)."""
    c = np.ascontiguousarray(c, float)
    n = np.ascontiguousarray(n, float)
    front = np.ascontiguousarray(n[:, 0] > 0.0)
    phi, a, keep = ik_candidates(model, c, normal_angle, ranges, offset, mask=front)
    index = np.empty(keep.size, np.int64)
    offsets = np.empty(keep.size + 1, np.int64)
    m, k, seg = _select(keep, index, offsets)
    out = (np.empty(m), np.empty((m, 2)), np.empty(m, np.int64), np.empty(m),
           np.empty(m), np.empty((m, 2)), np.empty((m, 2)), np.empty((m, 2)))
    _gather(np.ascontiguousarray(angle, float), c, n, np.ascontiguousarray(r_o, float), phi,
            a, keep, index, m, *out)
    return out, tuple(seg[offsets[j]:offsets[j + 1]] for j in range(k))


def select_poses(keep: np.ndarray) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, ...]]:
    """(rows (m,), cols (m,), segments) of the kept candidates keep (n, 4): `poses.
    feasible_poses`' column-major order and its segments (circular runs of one column), in
    one compiled pass."""
    keep = np.ascontiguousarray(keep, np.bool_)
    index = np.empty(keep.size, np.int64)
    offsets = np.empty(keep.size + 1, np.int64)
    m, k, seg = _select(keep, index, offsets)
    rows, cols = np.divmod(index[:m], 4)
    return rows, cols, tuple(seg[offsets[j]:offsets[j + 1]] for j in range(k))
