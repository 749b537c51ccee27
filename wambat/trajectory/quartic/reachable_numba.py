"""The quartic's reachable sets, form (b), as one compiled loop over states (numba).

The same closed forms, in the same order of operations, as the NumPy reference
`_quartic_reachable._reachable` with `_bounds_order`, `_start_on_limit` and
`_roots.root_candidates`
(polish off): for each state and each derivative order k of θ, the stationary points of the
bound H(u) = (L − P⁽ᵏ⁾(u))/B⁽ᵏ⁾(u) are the real parts of the roots of a quartic (angle), a cubic
(velocity) and a quadratic (acceleration) — Ferrari, Cardano / trigonometric, the stable
quadratic formula — plus the fixed times next to the zeros of B and t*. The interval is
[max of the lower bounds, min of the upper bounds]; see docs/trajectory.md for the derivation.

The NumPy version evaluates every branch on whole arrays and picks with `np.where`; here a
state takes only its branch, and candidates outside (0, 1] are skipped before H is evaluated
(they are masked out in the reference); the cheap bounds come first and a state stops once
its interval is empty; and a limit whose constraint provably holds with a margin on the
interval found so far (Bernstein coefficients) is not solved, since none of its candidates
could narrow the interval (`reachable_bounds`). Results agree with the reference to rounding
(tested on 4.5·10⁴ random and degenerate cases per free variable). The states are split into
`CHUNKS` contiguous parts run on numba's threads (`reachable_bounds`; each part the serial
loop `reachable_range`, bit for bit the same intervals). `error_model="numpy"`: a
division by zero gives inf/NaN as in NumPy instead of raising. Compiled on first use and
cached on disk (`cache=True`); `available()` tells whether numba imports.
"""

from __future__ import annotations

import math

import numpy as np

try:
    import numba
except ImportError:   # the NumPy reference is used instead
    numba = None  # type: ignore[assignment]   # `available()` is then False


def _load_tbb() -> str | None:
    """Load the TBB library of the `tbb` package globally, so that numba's TBB threading layer
    finds it: that layer links libtbb.so.12 by name only, and pip puts the library in
    <prefix>/lib, which the loader does not search in a virtual environment (numba then
    silently takes OpenMP, whose threads make a call wait for a thread the host has put
    aside: docs/trajectory.md). Returns the path loaded, or None (no `tbb` package, or it
    did not load: numba picks its next layer, as it would anyway). Not loaded when
    NUMBA_THREADING_LAYER names another layer, or when the process has a libtbb.so.12
    already (the host's own: numba then uses that one)."""
    import ctypes
    import importlib.metadata
    import os

    layer = os.environ.get("NUMBA_THREADING_LAYER", "default").lower()
    if layer not in ("default", "tbb", "safe", "threadsafe", "forksafe"):
        return None
    try:
        ctypes.CDLL("libtbb.so.12", mode=os.RTLD_NOLOAD | ctypes.RTLD_GLOBAL)
        return None                        # loaded already
    except OSError:
        pass
    try:
        files = importlib.metadata.files("tbb") or []
    except importlib.metadata.PackageNotFoundError:
        return None
    for file in files:
        if file.name == "libtbb.so.12":
            path = str(file.locate())
            try:
                ctypes.CDLL(path, mode=ctypes.RTLD_GLOBAL)
            except OSError:
                return None
            return path
    return None


TBB_LIBRARY = _load_tbb() if numba is not None else None

__all__ = ["CHUNKS", "SERIAL_BELOW", "TBB_LIBRARY", "available", "inputs_within",
           "order_tables", "reachable_bounds", "reachable_range"]

_SQRT3 = math.sqrt(3.0)


def available() -> bool:
    """Whether numba imports (else `quartic` falls back to its NumPy path)."""
    return numba is not None


def _jit(fn):
    """numba.njit(cache=True, fastmath=False) with NumPy's float error model. The helpers take
    and return scalars only: a compiled call with array arguments costs an atomic reference
    count per array, which made an earlier version with per-order helper functions 2–8×
    slower."""
    if numba is None:
        return fn
    return numba.njit(cache=True, fastmath=False, error_model="numpy", nogil=True)(fn)


_scalar_jit = _jit

# `reachable_bounds` splits the states into this many parts, run on numba's threads (the
# cores of the machine unless NUMBA_NUM_THREADS says otherwise); with fewer states than
# SERIAL_BELOW one part (a thread's start costs more than such a loop).
CHUNKS = 8
SERIAL_BELOW = 64


def _parallel_jit(fn):
    """As `_jit`, with numba's parallel loops (`_prange`)."""
    if numba is None:
        return fn
    return numba.njit(cache=True, fastmath=False, error_model="numpy", nogil=True,
                      parallel=True)(fn)


_prange = range if numba is None else numba.prange


def order_tables(orders, near_start: dict, side_step: float) -> tuple:
    """Pack the constants of `_quartic_reachable._ORDERS[free]` (three `_Order`s).

    Returns (B (3, 5), DP (3, 5, 5), DL (3, 5), Ucpow (3, 3, 5), Bc (3, 3), ints (4, 3) =
    [len(B), degree of D, zero order m of B, number of fixed times], reals (2, 3) = [the zero
    of B in (0, 1] or NaN, NEAR_START[m]], Bern (3, 5, 5) power → Bernstein maps, bB (3, 5)
    the Bernstein coefficients of B, sB (3,) = Σ|B_i|) per order k;
    the fixed times' powers and B values are computed exactly as the reference computes them.
    """
    B = np.zeros((3, 5))
    n_B = np.zeros(3, np.int64)
    DP = np.zeros((3, 5, 5))
    DL = np.zeros((3, 5))
    degree = np.zeros(3, np.int64)
    singular = np.full(3, np.nan)
    zero_order = np.zeros(3, np.int64)
    near = np.zeros(3)
    Ucpow = np.zeros((3, 3, 5))
    Bc = np.zeros((3, 3))
    n_fixed = np.zeros(3, np.int64)
    for k, order in enumerate(orders):
        n = 5 - k
        B[k, :len(order.B)] = order.B
        n_B[k] = len(order.B)
        DP[k, :order.D_of_P.shape[0], :n] = order.D_of_P
        DL[k, :order.D_of_L.shape[0]] = order.D_of_L
        degree[k] = order.D_of_P.shape[0] - 1
        if len(order.singular) > 1:
            raise ValueError("the compiled kernel handles one zero of B per order")
        if order.singular:
            singular[k] = order.singular[0]
        zero_order[k] = order.zero_order
        near[k] = near_start[order.zero_order]
        fixed = [r + d for r in order.singular for d in (-side_step, side_step) if r + d < 1.0]
        fixed += [1.0] if order.endpoint else []
        Uc = np.array(fixed)
        n_fixed[k] = len(fixed)
        Ucpow[k, :len(fixed), :n] = Uc[:, None] ** np.arange(n)
        Bc[k, :len(fixed)] = np.polynomial.polynomial.polyval(Uc, order.B)
    ints = np.array([n_B, degree, zero_order, n_fixed])
    reals = np.array([singular, near])
    Bern = _bernstein_tables()
    bB = np.einsum("kji,ki->kj", Bern, B)
    return B, DP, DL, Ucpow, Bc, ints, reals, Bern, bB, np.abs(B).sum(axis=1)


def _bernstein_tables() -> np.ndarray:
    """(3, 5, 5): row k maps the power coefficients a_i of a polynomial of degree 4 − k on
    [0, 1] to its Bernstein coefficients b_j = Σ_{i ≤ j} C(j, i)/C(d, i) a_i (d = 4 − k)."""
    out = np.zeros((3, 5, 5))
    for k in range(3):
        d = 4 - k
        for j in range(d + 1):
            for i in range(j + 1):
                out[k, j, i] = math.comb(j, i) / math.comb(d, i)
    return out


# --- closed-form roots (as `_roots`, polish off), one polynomial at a time --------------------

@_scalar_jit
def _sign(x):
    """np.sign of a float (NaN stays NaN)."""
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return x


@_scalar_jit
def _maximum(a, b):
    """np.maximum: NaN propagates."""
    if a != a or b != b:
        return a + b
    return a if a >= b else b


@_scalar_jit
def _minimum(a, b):
    """np.minimum: NaN propagates."""
    if a != a or b != b:
        return a + b
    return a if a <= b else b


@_jit
def _quadratic(a, b, c):
    disc = b * b - 4.0 * a * c
    sq = math.sqrt(abs(disc))
    q = -0.5 * (b + math.copysign(sq, b))
    if disc >= 0.0:
        r1 = q / a
        r2 = c / q
    else:
        r1 = -0.5 * b / a
        r2 = r1
    if a == 0.0:
        r2 = -c / b
    return r1, r2


@_scalar_jit
def _depressed(b, c, d):
    shift = b / 3.0
    mp = (b * shift - c) / 3.0
    half_q = 0.5 * ((2.0 * shift * shift - c) * shift + d)
    return shift, half_q, mp, half_q * half_q - mp * mp * mp


@_scalar_jit
def _cardano(half_q, mp, delta):
    A = -math.copysign(np.cbrt(abs(half_q) + math.sqrt(abs(delta))), half_q)
    return A + mp / A if A != 0.0 else 0.0


@_scalar_jit
def _trig(half_q, mp):
    smp = math.sqrt(abs(mp))
    arg = -half_q / (mp * smp) if mp > 0.0 else 0.0
    if arg != arg:
        cos_a = arg
    else:
        cos_a = math.cos(math.acos(min(max(arg, -1.0), 1.0)) / 3.0)
    return smp, cos_a, math.sqrt(_maximum(1.0 - cos_a * cos_a, 0.0))


@_jit
def _cubic(b, c, d):
    shift, half_q, mp, delta = _depressed(b, c, d)
    if delta > 0.0:
        y1 = _cardano(half_q, mp, delta)
        half = -0.5 * y1
        return y1 - shift, half - shift, half - shift
    smp, cos_a, sin_a = _trig(half_q, mp)
    return (2.0 * smp * cos_a - shift, smp * (_SQRT3 * sin_a - cos_a) - shift,
            -smp * (_SQRT3 * sin_a + cos_a) - shift)


@_scalar_jit
def _cubic_largest(b, c, d):
    shift, half_q, mp, delta = _depressed(b, c, d)
    if delta > 0.0:
        return _cardano(half_q, mp, delta) - shift
    smp, cos_a, _ = _trig(half_q, mp)
    return 2.0 * smp * cos_a - shift


@_jit
def _quartic(b, c, d, e):
    shift = 0.25 * b
    b2 = b * b
    p = c - 0.375 * b2
    q = (0.125 * b2 - 0.5 * c) * b + d
    r = (-3.0 / 256.0 * b2 + c / 16.0) * b2 - 0.25 * b * d + e
    m = _maximum(_cubic_largest(p, 0.25 * p * p - r, -0.125 * q * q), 0.0)
    s = math.sqrt(2.0 * m)
    if s <= 1e-12 * (abs(p) + math.sqrt(abs(r))):   # biquadratic y⁴ + p y² + r = 0
        disc = math.sqrt(_maximum(p * p - 4.0 * r, 0.0))
        z1 = math.sqrt(_maximum(0.5 * (-p + disc), 0.0))
        z2 = math.sqrt(_maximum(0.5 * (-p - disc), 0.0))
        return z1 - shift, -z1 - shift, z2 - shift, -z2 - shift
    t = q / (2.0 * s)
    h = 0.5 * p + m
    e1 = 0.5 * math.sqrt(_maximum(s * s - 4.0 * (h - t), 0.0))
    e2 = 0.5 * math.sqrt(_maximum(s * s - 4.0 * (h + t), 0.0))
    hs = 0.5 * s
    return -hs + e1 - shift, -hs - e1 - shift, hs + e2 - shift, hs - e2 - shift


@_jit
def _roots(c0, c1, c2, c3, c4, n):
    """Real parts of the roots of Σ c_i x^i of degree n ∈ {2, 3, 4}, NaN-padded to four; a
    negligible leading coefficient (DEGENERATE = 1e-8) lowers the degree."""
    nan = np.nan
    if n == 4:
        scale = _maximum(_maximum(_maximum(abs(c0), abs(c1)), abs(c2)), abs(c3))
        if not abs(c4) <= 1e-8 * scale:
            inv = 1.0 / c4
            return _quartic(c3 * inv, c2 * inv, c1 * inv, c0 * inv)
        n = 3
    if n == 3:
        scale = _maximum(_maximum(abs(c0), abs(c1)), abs(c2))
        if not abs(c3) <= 1e-8 * scale:
            inv = 1.0 / c3
            r1, r2, r3 = _cubic(c2 * inv, c1 * inv, c0 * inv)
            return r1, r2, r3, nan
    r1, r2 = _quadratic(c2, c1, c0)
    return r1, r2, nan, nan


@_jit
def _horner(c0, c1, c2, c3, c4, n, u):
    """Σ c_i u^i, i < n, in the order of operations of `_quartic_reachable._horner`."""
    if n == 5:
        return (((c4 * u + c3) * u + c2) * u + c1) * u + c0
    if n == 4:
        return ((c3 * u + c2) * u + c1) * u + c0
    if n == 3:
        return (c2 * u + c1) * u + c0
    return c1 * u + c0


# --- the input checks of the common call ----------------------------------------------------

@_jit
def inputs_within(phi_a, omega_a, psi_a, given, a0, a1, v0, v1, s0, s1):
    """Whether every start lies within its ranges [a0, a1], [v0, v1], [s0, s1] and every
    given value is finite (1-d arrays of one length; NaN fails): the checks of
    `validate_problem` and `finite_array` in one pass, for the call that passes them."""
    for i in range(phi_a.shape[0]):
        if not (a0 <= phi_a[i] <= a1 and v0 <= omega_a[i] <= v1 and s0 <= psi_a[i] <= s1):
            return False
        g = given[i]
        if not g - g == 0.0:      # inf − inf and NaN are NaN
            return False
    return True


# --- the kernel: one state at a time ----------------------------------------------------------
# Tables (from `order_tables`): B (3, 5), DP (3, 5, 5), DL (3, 5), Ucpow (3, 3, 5), Bc (3, 3);
# ints (4, 3) = len(B), degree of D, zero order m of B, number of fixed times; reals (2, 3) =
# the zero r of B in (0, 1] (NaN: none), NEAR_START[m]. max/min of the same candidate values in
# any order are the same numbers, so the kinds of candidates and the orders are taken cheapest
# first and a state stops as soon as its interval is empty: that changes no result.

@_parallel_jit
def reachable_bounds(phi_a, omega_a, psi_a, given, tau, lims, velocity, B, DP, DL, Ucpow, Bc,
                     ints, reals, Bern, bB, sB, rounding, side_step, prune_margin, out_lo,
                     out_hi):
    """`reachable_range` over all states, in `CHUNKS` contiguous parts run on numba's
    threads (below `SERIAL_BELOW` states one part, on the calling thread)."""
    n = phi_a.shape[0]
    parts = 1 if n < SERIAL_BELOW else min(CHUNKS, n)
    if parts == 1:    # on this thread: a parallel region of one part still waits for the
        reachable_range(0, n, phi_a, omega_a, psi_a, given, tau, lims, velocity, B, DP, DL,
                        Ucpow, Bc, ints, reals, Bern, bB, sB, rounding, side_step,
                        prune_margin, out_lo, out_hi)     # pool's threads (ms when loaded)
        return
    for c in _prange(parts):
        reachable_range(c * n // parts, (c + 1) * n // parts, phi_a, omega_a, psi_a, given,
                        tau, lims, velocity, B, DP, DL, Ucpow, Bc, ints, reals, Bern, bB, sB,
                        rounding, side_step, prune_margin, out_lo, out_hi)


@_jit
def reachable_range(first, stop, phi_a, omega_a, psi_a, given, tau, lims, velocity, B, DP, DL,
                    Ucpow, Bc, ints, reals, Bern, bB, sB, rounding, side_step, prune_margin,
                    out_lo, out_hi):
    """The reachable interval [out_lo, out_hi] (NaN where empty) for the states first..stop − 1
    (1-d arrays).

    velocity: the free variable is W = ω τ for given φ (else φ for given ω); lims (3, 2):
    the angle, velocity, acceleration ranges × τ^k; the tables from `order_tables`.

    prune_margin > 0: a limit L whose constraint provably holds with a margin m at both ends
    of the interval found so far (so, being linear in x, on all of it), shown by the Bernstein
    coefficients of P⁽ᵏ⁾ + x B⁽ᵏ⁾, gives bounds H from all its candidates outside that interval
    by at least m/|B(u)|, far more than their rounding (m = prune_margin × the size of the
    limits and of the terms): its roots are not solved, and the result is the same. 0 solves
    every limit, as the reference does.
    """
    P = np.zeros((3, 5))    # row k: the x-free part of d^kθ/du^k, ascending in u
    bP = np.zeros((3, 5))   # Bernstein coefficients of the rows of P
    d = np.zeros(5)         # the stationarity polynomial of one order and limit
    for s in range(first, stop):
        out_lo[s] = np.nan
        out_hi[s] = np.nan
        pa, wa_, sa = phi_a[s], omega_a[s], psi_a[s]
        w_a = wa_ * tau
        a_a = sa * tau * tau
        if velocity:
            dphi = given[s] - pa
            omega = 0.0
        else:
            dphi = 0.0 - pa
            omega = given[s]
        P[0, 0] = pa + 0.0 * dphi                                  # eqs. (92)-(96) × τ^i
        P[0, 1] = w_a + 0.0 * dphi
        P[0, 2] = 0.5 * a_a + 0.0 * dphi
        P[0, 3] = 4.0 * dphi - (omega + 3.0 * wa_) * tau - a_a
        P[0, 4] = -3.0 * dphi + (omega + 2.0 * wa_) * tau + 0.5 * a_a
        for k in range(1, 3):   # d/du
            for i in range(4 - k + 1):
                P[k, i] = P[k - 1, i + 1] * (i + 1.0)
        ok = True
        for k in range(3):      # the x-free constraint at the zero r of B⁽ᵏ⁾: P⁽ᵏ⁾(r) in range
            r = reals[0, k]
            if r == r:
                slack = rounding * max(abs(lims[k, 0]), abs(lims[k, 1]))
                value = _horner(P[k, 0], P[k, 1], P[k, 2], P[k, 3], P[k, 4], 5 - k, r)
                ok = ok and value >= lims[k, 0] - slack and value <= lims[k, 1] + slack
        if not ok:
            continue
        lower = -np.inf
        upper = np.inf
        for k in range(3):      # the fixed times: beside the zero of B, and t* where B(1) ≠ 0
            for side in range(2):
                L = lims[k, side]
                sgn = -1.0 if side == 0 else 1.0
                for c in range(ints[3, k]):
                    acc = 0.0
                    for i in range(5 - k):
                        acc += Ucpow[k, c, i] * P[k, i]
                    b = Bc[k, c]
                    H = (L - acc) / b
                    if sgn * b > 0.0:
                        upper = _minimum(upper, H)
                    else:
                        lower = _maximum(lower, H)
        if not lower <= upper:
            continue
        for k in range(3):      # a start value exactly on a limit: the bound at u → 0⁺
            slack = rounding * max(1.0, abs(lims[k, 0]), abs(lims[k, 1]))
            m = ints[2, k]      # B ~ b_m u^m: −P_m/b_m if tangential, else ±∞ (or infeasible)
            b_m = B[k, m]
            for side in range(2):
                if not abs(P[k, 0] - lims[k, side]) <= slack:
                    continue
                is_upper = (-1.0 if side == 0 else 1.0) * b_m > 0.0
                undecided = True
                for j in range(1, m):
                    lead = P[k, j] if (undecided and abs(P[k, j]) > slack) else 0.0
                    h_sign = -_sign(lead) * _sign(b_m)
                    if lead != 0.0 and ((is_upper and h_sign < 0) or
                                        (not is_upper and h_sign > 0)):
                        ok = False
                    undecided = undecided and lead == 0.0
                if undecided:
                    H = -P[k, m] / b_m
                    if H == H:
                        if is_upper:
                            upper = min(upper, H)
                        else:
                            lower = max(lower, H)
        if not ok:
            continue
        if prune_margin > 0.0:
            for k in range(3):
                for j in range(5 - k):
                    acc = 0.0
                    for i in range(j + 1):
                        acc += Bern[k, j, i] * P[k, i]
                    bP[k, j] = acc
        for k in range(2, -1, -1):   # stationary points: quadratic, cubic, then quartic
            n = 5 - k
            deg = ints[1, k]
            r = reals[0, k]
            has_r = r == r
            on_slack = rounding * max(1.0, abs(lims[k, 0]), abs(lims[k, 1]))
            x0, x1 = lower, upper
            lo_hull = np.inf     # hull of P⁽ᵏ⁾ + x B⁽ᵏ⁾ over both ends x0, x1
            hi_hull = -np.inf
            for j in range(n):
                b0 = bP[k, j] + x0 * bB[k, j]
                b1 = bP[k, j] + x1 * bB[k, j]
                lo_hull = min(lo_hull, b0, b1)
                hi_hull = max(hi_hull, b0, b1)
            size = max(abs(lims[k, 0]), abs(lims[k, 1])) + max(abs(x0), abs(x1)) * sB[k]
            for i in range(n):
                size += abs(P[k, i])
            margin = prune_margin * size
            prune = prune_margin > 0.0 and math.isfinite(margin)   # not with infinite bounds
            for side in range(2):
                L = lims[k, side]
                sgn = -1.0 if side == 0 else 1.0
                if prune and ((side == 0 and lo_hull >= L + margin) or
                              (side == 1 and hi_hull <= L - margin)):
                    continue
                for j in range(deg + 1):     # D = D_of_P · P⁽ᵏ⁾ + L · D_of_L
                    acc = 0.0
                    for i in range(n):
                        acc += DP[k, j, i] * P[k, i]
                    d[j] = acc + L * DL[k, j]
                U = _roots(d[0], d[1], d[2], d[3], d[4], deg)
                on = abs(P[k, 0] - L) <= on_slack
                for c in range(deg):
                    u = U[c]
                    if not (u > 0.0 and u <= 1.0):
                        continue
                    if on and u < reals[1, k]:
                        continue
                    if has_r and not (abs(u - r) >= side_step):
                        continue
                    Bu = _horner(B[k, 0], B[k, 1], B[k, 2], B[k, 3], B[k, 4], ints[0, k], u)
                    H = (L - _horner(P[k, 0], P[k, 1], P[k, 2], P[k, 3], P[k, 4], n, u)) / Bu
                    if not math.isfinite(H):
                        continue
                    if sgn * Bu > 0.0:
                        upper = min(upper, H)
                    else:
                        lower = max(lower, H)
            if not lower <= upper:
                break
        if velocity:
            lower = lower / tau
            upper = upper / tau
        if lower <= upper:
            out_lo[s] = lower
            out_hi[s] = upper
