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

import numpy as np

__all__ = ["DEGENERATE", "polyval", "root_candidates"]

DEGENERATE = 1e-8    # relative size below which a leading coefficient counts as zero
_SQRT3 = np.sqrt(3.0)
_TWO_PI_3 = 2.0 * np.pi / 3.0


def polyval(c: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Σ c[..., i] x^i by Horner; c: (..., n+1) ascending coefficients, x broadcast to (...)."""
    n = c.shape[-1] - 1
    out = c[..., n] * np.ones_like(x) if n == 0 else c[..., n] * x + c[..., n - 1]
    for i in range(n - 2, -1, -1):
        out = out * x + c[..., i]
    return out


def _polish(c: np.ndarray, x: np.ndarray) -> np.ndarray:
    """One Newton step on Σ c_i x^i from x (..., k), kept only where it lowers |p(x)|."""
    n = c.shape[-1] - 1
    cc = c[..., None, :]
    dcc = (c[..., 1:] * np.arange(1, n + 1))[..., None, :]
    p = polyval(cc, x)
    x_new = x - p / polyval(dcc, x)
    return np.where(np.abs(polyval(cc, x_new)) < np.abs(p), x_new, x)


def _quadratic(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Real parts of the roots of a x² + b x + c (a may be 0): (..., 2), inf/NaN if none."""
    disc = b * b - 4.0 * a * c
    sq = np.sqrt(np.abs(disc))
    q = -0.5 * (b + np.copysign(sq, b))  # no cancellation
    r1 = np.where(disc >= 0.0, q / a, -0.5 * b / a)
    r2 = np.where(disc >= 0.0, c / q, r1)
    r2 = np.where(a == 0.0, -c / b, r2)
    return np.stack([r1, r2], axis=-1)


def _cubic(b: np.ndarray, c: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Monic cubic x³ + b x² + c x + d: real parts of its roots (..., 3) and its largest real root.

    Trigonometric form for three real roots, Cardano (written without cancellation) otherwise;
    a complex pair contributes its real part.
    """
    shift = b / 3.0
    p = c - b * shift
    q = (2.0 * shift * shift - c) * shift + d
    half_q = 0.5 * q
    mp = -p / 3.0
    delta = half_q * half_q - mp * mp * mp
    one = delta > 0.0
    # one real root: y = A + mp/A, A = −sign(q)·cbrt(|q|/2 + √Δ)
    A = -np.copysign(np.cbrt(np.abs(half_q) + np.sqrt(np.abs(delta))), q)
    y1 = A + np.where(A != 0.0, mp / np.where(A != 0.0, A, 1.0), 0.0)
    # three real roots (Δ ≤ 0 implies mp ≥ 0)
    mpp = np.maximum(mp, 0.0)
    smp = np.sqrt(mpp)
    arg = -half_q / np.where(mpp > 0.0, mpp * smp, 1.0)
    ang = np.arccos(np.clip(arg, -1.0, 1.0)) / 3.0
    r = 2.0 * smp
    t0 = r * np.cos(ang)
    t1 = r * np.cos(ang - _TWO_PI_3)
    t2 = r * np.cos(ang + _TWO_PI_3)
    half = -0.5 * y1
    roots = np.stack([np.where(one, y1, t0), np.where(one, half, t1), np.where(one, half, t2)],
                     axis=-1) - shift[..., None]
    return roots, roots[..., 0]


def _quartic(b: np.ndarray, c: np.ndarray, d: np.ndarray, e: np.ndarray) -> np.ndarray:
    """Real parts of the roots (..., 4) of the monic quartic x⁴ + b x³ + c x² + d x + e.

    Ferrari with the largest real root m ≥ 0 of the resolvent 8m³ + 8p m² + (2p² − 8r) m − q²
    (one exists since the resolvent is −q² ≤ 0 at m = 0); at m = 0 the depressed quartic is
    biquadratic.
    """
    shift = 0.25 * b
    b2 = b * b
    p = c - 0.375 * b2
    q = (0.125 * b2 - 0.5 * c) * b + d
    r = (-3.0 / 256.0 * b2 + c / 16.0) * b2 - 0.25 * b * d + e
    _, m = _cubic(p, 0.25 * p * p - r, -0.125 * q * q)
    m = np.maximum(m, 0.0)
    s = np.sqrt(2.0 * m)
    scale = np.abs(p) + np.sqrt(np.abs(r))
    biq = s <= 1e-12 * scale
    t = np.where(biq, 0.0, q / np.where(biq, 1.0, 2.0 * s))
    h = 0.5 * p + m
    # y² + s y + (h − t) = 0 and y² − s y + (h + t) = 0; a negative discriminant gives ∓s/2
    d1 = s * s - 4.0 * (h - t)
    d2 = s * s - 4.0 * (h + t)
    e1 = 0.5 * np.sqrt(np.maximum(d1, 0.0))
    e2 = 0.5 * np.sqrt(np.maximum(d2, 0.0))
    # biquadratic y⁴ + p y² + r = 0: y² = z = (−p ± √(p² − 4r))/2; real parts ±√z or 0
    disc = np.sqrt(np.maximum(p * p - 4.0 * r, 0.0))
    z1 = np.sqrt(np.maximum(0.5 * (-p + disc), 0.0))
    z2 = np.sqrt(np.maximum(0.5 * (-p - disc), 0.0))
    hs = 0.5 * s
    roots = np.stack([np.where(biq, z1, -hs + e1), np.where(biq, -z1, -hs - e1),
                      np.where(biq, z2, hs + e2), np.where(biq, -z2, hs - e2)], axis=-1)
    return roots - shift[..., None]


def root_candidates(c: np.ndarray) -> np.ndarray:
    """Real parts of the roots of Σ c[..., i] x^i, polished: (..., n) for degree n ∈ {1..4}.

    c: (..., n+1) ascending real coefficients. Entries are NaN/inf where a polynomial has
    fewer roots (lower degree, identically zero). A negligible leading coefficient lowers the
    degree for that element (see the module docstring).
    """
    c = np.asarray(c, dtype=float)
    n = c.shape[-1] - 1
    with np.errstate(all="ignore"):
        return _root_candidates(c, n)


def _root_candidates(c: np.ndarray, n: int) -> np.ndarray:
    if n == 1:
        return (-c[..., 0] / c[..., 1])[..., None]
    if n == 2:
        return _polish(c, _quadratic(c[..., 2], c[..., 1], c[..., 0]))
    lead = c[..., n]
    degenerate = np.abs(lead) <= DEGENERATE * np.max(np.abs(c[..., :n]), axis=-1)
    inv = 1.0 / lead
    if n == 3:
        full = _cubic(c[..., 2] * inv, c[..., 1] * inv, c[..., 0] * inv)[0]
    elif n == 4:
        full = _quartic(c[..., 3] * inv, c[..., 2] * inv, c[..., 1] * inv, c[..., 0] * inv)
    else:
        raise ValueError(f"root_candidates handles degree 1 to 4, got {n}")
    if np.any(degenerate):
        idx = np.nonzero(degenerate)
        lower = _root_candidates(c[idx][..., :n], n - 1)
        full[idx] = np.concatenate([lower, np.full(lower.shape[:-1] + (1,), np.nan)], axis=-1)
    return _polish(c, full)
