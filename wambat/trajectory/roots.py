"""Vectorized closed-form roots of real polynomials of degree ≤ 4 (used by the quartic's checks).

`root_candidates(c)` returns, for every polynomial of a batch, the real parts of all its
roots (Cardano / trigonometric form for cubics, Ferrari with the resolvent cubic for
quartics), each polished by Newton steps on the original polynomial. Real parts of complex
pairs are kept on purpose: the callers evaluate a trajectory (or a bound) at the candidate
points, so an extra candidate inside the interval of interest can only add a real point of
the trajectory, never a false violation, while near a double root — where rounding turns two
real roots into a complex pair with a tiny imaginary part — the real part is the root.
A leading coefficient negligible against the others (|a_n| ≤ DEGENERATE · max |a_i|, on the
unit interval where the callers look) lowers the degree: the dropped term then moves a root
by about DEGENERATE/|p'|, and one Newton step on the full polynomial removes most of that.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["DEGENERATE", "polyval", "root_candidates"]

DEGENERATE = 1e-8    # relative size below which a leading coefficient counts as zero
_SQRT3 = np.sqrt(3.0)
_TWO_PI_3 = 2.0 * np.pi / 3.0


def polyval(c: Sequence[np.ndarray], x: np.ndarray) -> np.ndarray:
    """Σ c[i] x^i by Horner; c: ascending coefficients (arrays broadcasting against x)."""
    n = len(c) - 1
    if n == 0:
        return c[0] + 0.0 * x
    out = c[n] * x + c[n - 1]
    for i in range(n - 2, -1, -1):
        out = out * x + c[i]
    return out


def _polish(c: Sequence[np.ndarray], roots: list[np.ndarray]) -> list[np.ndarray]:
    """One Newton step on Σ c_i x^i from each root, kept only where it lowers |p(x)|."""
    dc = [i * c[i] for i in range(1, len(c))]
    out = []
    for x in roots:
        p = polyval(c, x)
        x_new = x - p / polyval(dc, x)
        out.append(np.where(np.abs(polyval(c, x_new)) < np.abs(p), x_new, x))
    return out


def _quadratic(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> list[np.ndarray]:
    """Real parts of the roots of a x² + b x + c (a may be 0); inf/NaN where none."""
    disc = b * b - 4.0 * a * c
    sq = np.sqrt(np.abs(disc))
    q = -0.5 * (b + np.copysign(sq, b))  # no cancellation
    real = disc >= 0.0
    r1 = np.where(real, q / a, -0.5 * b / a)
    r2 = np.where(real, c / q, r1)
    r2 = np.where(a == 0.0, -c / b, r2)
    return [r1, r2]


def _depressed(b: np.ndarray, c: np.ndarray, d: np.ndarray):
    """x = y − b/3 turns x³ + b x² + c x + d into y³ − 3 mp y + q: returns shift, q/2, mp, Δ."""
    shift = b / 3.0
    mp = (b * shift - c) / 3.0
    half_q = 0.5 * ((2.0 * shift * shift - c) * shift + d)
    return shift, half_q, mp, half_q * half_q - mp * mp * mp


def _cardano(half_q: np.ndarray, mp: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """The real root of y³ − 3 mp y + q where Δ > 0: y = A + mp/A, A = −sign(q)·cbrt(|q|/2 + √Δ)
    (written without cancellation)."""
    A = -np.copysign(np.cbrt(np.abs(half_q) + np.sqrt(np.abs(delta))), half_q)
    return np.where(A != 0.0, A + mp / A, 0.0)


def _trig(half_q: np.ndarray, mp: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where Δ ≤ 0 (so mp ≥ 0): √mp, cos α, sin α with cos 3α = −q/(2 mp^{3/2}); the roots are
    2√mp cos(α − 2πk/3), k = 0, 1, 2, the first the largest."""
    smp = np.sqrt(np.abs(mp))
    arg = np.where(mp > 0.0, -half_q / (mp * smp), 0.0)  # mp = 0: triple root
    cos_a = np.cos(np.arccos(np.clip(arg, -1.0, 1.0)) / 3.0)
    return smp, cos_a, np.sqrt(np.maximum(1.0 - cos_a * cos_a, 0.0))


def _cubic(b: np.ndarray, c: np.ndarray, d: np.ndarray) -> list[np.ndarray]:
    """Real parts of the roots of the monic cubic x³ + b x² + c x + d.

    Trigonometric form for three real roots, Cardano otherwise; a complex pair contributes its
    real part.
    """
    shift, half_q, mp, delta = _depressed(b, c, d)
    one = delta > 0.0
    y1 = _cardano(half_q, mp, delta)
    smp, cos_a, sin_a = _trig(half_q, mp)
    t0 = 2.0 * smp * cos_a
    t1 = smp * (_SQRT3 * sin_a - cos_a)     # 2√mp cos(α − 2π/3)
    t2 = -smp * (_SQRT3 * sin_a + cos_a)    # 2√mp cos(α + 2π/3)
    half = -0.5 * y1
    return [np.where(one, y1, t0) - shift, np.where(one, half, t1) - shift,
            np.where(one, half, t2) - shift]


def _cubic_largest(b: np.ndarray, c: np.ndarray, d: np.ndarray) -> np.ndarray:
    """The largest real root of the monic cubic x³ + b x² + c x + d."""
    shift, half_q, mp, delta = _depressed(b, c, d)
    smp, cos_a, _ = _trig(half_q, mp)
    return np.where(delta > 0.0, _cardano(half_q, mp, delta), 2.0 * smp * cos_a) - shift


def _quartic(b: np.ndarray, c: np.ndarray, d: np.ndarray, e: np.ndarray) -> list[np.ndarray]:
    """Real parts of the roots of the monic quartic x⁴ + b x³ + c x² + d x + e.

    Ferrari with the largest real root m ≥ 0 of the resolvent 8m³ + 8p m² + (2p² − 8r) m − q²
    (one exists since the resolvent is −q² ≤ 0 at m = 0); at m = 0 the depressed quartic is
    biquadratic.
    """
    shift = 0.25 * b
    b2 = b * b
    p = c - 0.375 * b2
    q = (0.125 * b2 - 0.5 * c) * b + d
    r = (-3.0 / 256.0 * b2 + c / 16.0) * b2 - 0.25 * b * d + e
    m = np.maximum(_cubic_largest(p, 0.25 * p * p - r, -0.125 * q * q), 0.0)
    s = np.sqrt(2.0 * m)
    biq = s <= 1e-12 * (np.abs(p) + np.sqrt(np.abs(r)))
    t = q / (2.0 * s)
    h = 0.5 * p + m
    # y² + s y + (h − t) = 0 and y² − s y + (h + t) = 0; a negative discriminant gives ∓s/2
    e1 = 0.5 * np.sqrt(np.maximum(s * s - 4.0 * (h - t), 0.0))
    e2 = 0.5 * np.sqrt(np.maximum(s * s - 4.0 * (h + t), 0.0))
    hs = 0.5 * s
    roots = [-hs + e1 - shift, -hs - e1 - shift, hs + e2 - shift, hs - e2 - shift]
    if np.any(biq):
        # biquadratic y⁴ + p y² + r = 0: y² = (−p ± √(p² − 4r))/2; real parts ±√z or 0
        disc = np.sqrt(np.maximum(p * p - 4.0 * r, 0.0))
        z1 = np.sqrt(np.maximum(0.5 * (-p + disc), 0.0))
        z2 = np.sqrt(np.maximum(0.5 * (-p - disc), 0.0))
        roots = [np.where(biq, z - shift, x)
                 for z, x in zip((z1, -z1, z2, -z2), roots, strict=True)]
    return roots


def root_candidates(c: Sequence[np.ndarray], polish: bool = True) -> list[np.ndarray]:
    """Real parts of the roots of Σ c[i] x^i (ascending coefficient arrays), degree n ∈ {1..4}.

    Returns n arrays of the broadcast shape; entries are NaN/inf where a polynomial has fewer
    roots (lower degree, identically zero). A negligible leading coefficient lowers the degree
    for that element (see the module docstring). `polish`: one Newton step on each root.
    """
    c = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in c))
    shape = c[0].shape
    with np.errstate(all="ignore"):
        roots = _root_candidates([np.atleast_1d(x) for x in c], len(c) - 1, polish)
    return [r.reshape(shape) for r in roots]


def _root_candidates(c: list[np.ndarray], n: int, polish: bool) -> list[np.ndarray]:
    if n == 1:
        return [-c[0] / c[1]]
    if n == 2:
        roots = _quadratic(c[2], c[1], c[0])
        return _polish(c, roots) if polish else roots
    lead = c[n]
    scale = np.abs(c[0])
    for x in c[1:n]:
        scale = np.maximum(scale, np.abs(x))
    degenerate = np.abs(lead) <= DEGENERATE * scale
    inv = 1.0 / lead
    if n == 3:
        roots = _cubic(c[2] * inv, c[1] * inv, c[0] * inv)
    elif n == 4:
        roots = _quartic(c[3] * inv, c[2] * inv, c[1] * inv, c[0] * inv)
    else:
        raise ValueError(f"root_candidates handles degree 1 to 4, got {n}")
    if np.any(degenerate):
        idx = np.nonzero(degenerate)
        lower = _root_candidates([x[idx] for x in c[:n]], n - 1, polish)
        for x, y in zip(roots, lower + [np.nan], strict=True):
            x[idx] = y
    return _polish(c, roots) if polish else roots
