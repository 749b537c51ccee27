"""The follow-through law's stop pieces compiled: `follow_through.stop_pieces` in numba.

The same law (the time-optimal jerk-limited stop of `wambat.trajectory.follow_through`: at
most three phases of constant jerk per joint, this project's derivation; the paper has none)
with the same IEEE operations in the same order, so the pieces are equal bit for bit (tested
on thousands of random states against `stop_pieces`). It exists for the arm side's fast path
(`wambat.link.segment_check`), which builds a segment's motion without Python floats.

Python's `max(x, y)` is "y if y > x else x" and `min(x, y)` "y if y < x else x"; `_pmax`
and `_pmin` keep those (NaN included), so a state whose figures overflow gives the same
pieces as the Python law does.

Shapes: `stop_pieces_into(angle (2,), velocity (2,), acceleration (2,), magnitudes (2, 2),
breaks (7,), coefficients (6, 2, 5))` fills the first n + 1 breaks [s from t*] and n pieces
(c0..c4 of each joint in the piece's own time, c4 = 0) and returns n (0: both at rest, breaks
[0]). magnitudes[k] = (A, J) of joint k (`follow_through.magnitudes`) [rad/s², rad/s³].
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["MAX_BREAKS", "MAX_PIECES", "joint_table", "stop_pieces_arrays", "stop_pieces_into"]

MAX_BREAKS = 7      # 0 and three phase ends per joint (0 shared)
MAX_PIECES = MAX_BREAKS - 1


@numba.njit(cache=True, inline="always")
def _pmax(x, y):
    """Python's max(x, y) of two floats."""
    return y if y > x else x


@numba.njit(cache=True, inline="always")
def _pmin(x, y):
    """Python's min(x, y) of two floats."""
    return y if y < x else x


@numba.njit(cache=True)
def joint_table(theta, omega, alpha, A, J, breaks, starts, jerks):
    """One joint's stop (`follow_through._table` and `scalar_phases`): breaks (4,), the
    phase-start states starts (4, 3) (θ, ω, α), jerks (3,) (the middle one 0)."""
    v1 = omega + alpha * abs(alpha) / (2.0 * J)
    sigma = -1.0 if v1 < 0.0 else 1.0
    w, a = sigma * omega, sigma * alpha
    peak = -np.sqrt(_pmax(J * w + 0.5 * a * a, 0.0))
    a_p, t2 = peak, 0.0
    if peak < -A:
        a_p, t2 = -A, _pmax((w + a * a / (2.0 * J) - A * A / J) / A, 0.0)
    if a < -A:                   # braking beyond Ψ at t*: first back to −A at +J
        t1 = (-A - a) / J
        t2 = _pmax((w - a * a / (2.0 * J)) / A, 0.0)
        jerks[0] = sigma * J
    else:
        t1 = _pmax((a - a_p) / J, 0.0)
        jerks[0] = -sigma * J
    t3 = -a_p / J
    jerks[1] = 0.0
    jerks[2] = sigma * J
    breaks[0], breaks[1], breaks[2], breaks[3] = 0.0, t1, t1 + t2, t1 + t2 + t3
    starts[0, 0], starts[0, 1], starts[0, 2] = theta, omega, alpha
    for k in range(3):
        t = (t1, t2, t3)[k]
        jerk = jerks[k]
        th, om, al = starts[k, 0], starts[k, 1], starts[k, 2]
        starts[k + 1, 0] = th + t * (om + t * (0.5 * al + t * jerk / 6.0))
        starts[k + 1, 1] = om + t * (al + 0.5 * t * jerk)
        starts[k + 1, 2] = al + t * jerk


@numba.njit(cache=True)
def stop_pieces_into(angle, velocity, acceleration, magnitudes, breaks, coefficients):
    """`stop_pieces` of both joints into breaks (MAX_BREAKS,) and coefficients
    (MAX_PIECES, 2, 5) (module docstring); returns the number of pieces n."""
    tables = np.empty((2, 4))
    starts = np.empty((2, 4, 3))
    jerks = np.empty((2, 3))
    for j in range(2):
        joint_table(angle[j], velocity[j], acceleration[j], magnitudes[j, 0],
                     magnitudes[j, 1], tables[j], starts[j], jerks[j])
    last = _pmax(tables[0, 3], tables[1, 3])
    # sorted({b for t in tables for b in t if b <= last}): the first of equal values kept
    m = 0
    for j in range(2):
        for i in range(4):
            b = tables[j, i]
            if not b <= last:
                continue
            seen = False
            for q in range(m):
                if breaks[q] == b:
                    seen = True
            if not seen:
                p = m                            # insert in order
                while p > 0 and breaks[p - 1] > b:
                    breaks[p] = breaks[p - 1]
                    p -= 1
                breaks[p] = b
                m += 1
    if m < 2:
        breaks[0] = 0.0
        return 0
    for i in range(m - 1):
        u = breaks[i]
        for j in range(2):
            c = coefficients[i, j]
            b = tables[j]
            if u >= b[3]:
                c[0], c[1], c[2], c[3], c[4] = starts[j, 3, 0], 0.0, 0.0, 0.0, 0.0
                continue
            k = 0 if u < b[1] else (1 if u < b[2] else 2)
            jerk = jerks[j, k]
            th, om, al = starts[j, k, 0], starts[j, k, 1], starts[j, k, 2]
            t = u - b[k]
            c[0] = th + t * (om + t * (0.5 * al + t * jerk / 6.0))
            c[1] = om + t * (al + 0.5 * t * jerk)
            c[2] = 0.5 * (al + t * jerk)
            c[3] = jerk / 6.0
            c[4] = 0.0
    return m - 1


def stop_pieces_arrays(angle, velocity, acceleration, magnitudes
                       ) -> tuple[np.ndarray, np.ndarray]:
    """`stop_pieces_into` as new arrays: breaks (n + 1,) [s from t*], coefficients (n, 2, 5)
    (for tests and callers off the fast path). magnitudes: (2, 2) (A, J) per joint."""
    breaks = np.empty(MAX_BREAKS)
    coefficients = np.empty((MAX_PIECES, 2, 5))
    n = stop_pieces_into(np.asarray(angle, dtype=float), np.asarray(velocity, dtype=float),
                         np.asarray(acceleration, dtype=float),
                         np.asarray(magnitudes, dtype=float), breaks, coefficients)
    return breaks[:n + 1].copy(), coefficients[:n].copy()
