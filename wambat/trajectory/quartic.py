"""The paper's trajectory generator: the quartic (59) with its exact range checks (60)-(64).

Joint k switches at t_a from its current trajectory to

    θ(t) = c0 + c1 s + c2 s² + c3 s³ + c4 s⁴,  s = t − t_a ∈ [0, τ],       eq. (59)

continuous in angle, velocity and acceleration at t_a and reaching (φ_k, ω_k) at t* = t_a + τ;
the coefficients are eqs. (92)-(96) (re-derived; the printed (95), (96) are right).

Two exact checks of eq. (60), θ ∈ Φ, θ̇ ∈ Ω, θ̈ ∈ Ψ on [t_a, t*]:

(a) `extrema` / `check`: the extreme values of θ, θ̇, θ̈ over [0, τ] from the endpoints and the
    real roots in (0, τ) of the cubic θ̇ (97) and the quadratic θ̈ (eqs. (61), (62)) and the
    vertex of θ̈ (eq. (64)), all in closed form (`wambat.trajectory._roots`);
(b) `reachable_velocities` / `reachable_angles`: for fixed φ_k the trajectory is affine in
    ω_k, so each constraint at each time is a half-line in ω_k and the passing set is one
    interval, [sup of lower bounds, inf of upper bounds] over t. The binding times are the
    stationary points of the bound as a function of time — roots of a quartic (angle), a
    cubic (velocity) and a quadratic (acceleration) in closed form — plus t* and the times
    where the constraint does not depend on ω_k. See docs/trajectory.md for the derivation.
The same holds with the roles of φ_k and ω_k exchanged.

Times are scaled to u = s/τ ∈ [0, 1] inside; C_i = c_i τ^i.
"""

from __future__ import annotations

import functools
import importlib.util
import math
from dataclasses import dataclass

import numpy as np
from numpy.polynomial import polynomial as npoly

from wambat.errors import InputError
from wambat.trajectory._roots import root_candidates
from wambat.trajectory.base import (
    CheckResult,
    JointLimits,
    StartState,
    Terminal,
    Violation,
    validate_problem,
)
from wambat.trajectory.intervals import IntervalUnion
from wambat.validate import finite_array

__all__ = [
    "BACKENDS",
    "QuarticExtrema",
    "QuarticGenerator",
    "QuarticTrajectory",
    "check",
    "check_one",
    "coefficients",
    "extrema",
    "plan",
    "reachable_angles",
    "reachable_velocities",
]


def _unit_coefficients(phi_a, omega_a, psi_a, phi, omega, tau) -> tuple[np.ndarray, ...]:
    """C_i = c_i τ^i of θ(u) = Σ C_i u^i, u = s/τ (each array of the broadcast shape)."""
    dphi = phi - phi_a
    w_a = omega_a * tau
    a_a = psi_a * tau * tau
    C0 = phi_a + 0.0 * dphi                                 # eq. (92)
    C1 = w_a + 0.0 * dphi                                   # eq. (93)
    C2 = 0.5 * a_a + 0.0 * dphi                             # eq. (94)
    C3 = 4.0 * dphi - (omega + 3.0 * omega_a) * tau - a_a   # eq. (95) × τ³
    C4 = -3.0 * dphi + (omega + 2.0 * omega_a) * tau + 0.5 * a_a  # eq. (96) × τ⁴
    return C0, C1, C2, C3, C4


def coefficients(start: StartState, terminal: Terminal, tau: float) -> np.ndarray:
    """(..., 5) coefficients c0..c4 of eq. (59) in s = t − t_a [rad/s^i], eqs. (92)-(96)."""
    phi_a, omega_a, psi_a = start.arrays()
    C = _unit_coefficients(phi_a, omega_a, psi_a, np.asarray(terminal.angle, float),
                           np.asarray(terminal.velocity, float), tau)
    c3, c4 = C[3] / tau**3, C[4] / tau**4
    return np.stack(np.broadcast_arrays(phi_a, omega_a, 0.5 * psi_a, c3, c4), axis=-1)


@dataclass(frozen=True)
class QuarticExtrema:
    """Extreme values over [t_a, t*] of angle [rad], velocity, acceleration, jerk (arrays)."""

    angle: tuple[np.ndarray, np.ndarray]
    velocity: tuple[np.ndarray, np.ndarray]
    acceleration: tuple[np.ndarray, np.ndarray]
    jerk: tuple[np.ndarray, np.ndarray]


def _inside(u: np.ndarray) -> np.ndarray:
    return (u > 0.0) & (u < 1.0)


def _range_at(ends: list[np.ndarray], candidates: list[np.ndarray], values) -> tuple:
    """(min, max) over the endpoint values and values(u) at the candidates u inside (0, 1)."""
    lo = np.minimum(ends[0], ends[1])
    hi = np.maximum(ends[0], ends[1])
    for u in candidates:
        with np.errstate(invalid="ignore", over="ignore"):   # NaN/inf candidates, masked
            v = values(u)
        inside = _inside(u)
        lo = np.minimum(lo, np.where(inside, v, np.inf))
        hi = np.maximum(hi, np.where(inside, v, -np.inf))
    return lo, hi


def _extrema_unit(C, phi, omega, tau) -> QuarticExtrema:
    C0, C1, C2, C3, C4 = C
    # angle: stationary points = real roots of the cubic θ̇ (97) in (0, τ), eq. (61)
    roots = root_candidates([C1, 2 * C2, 3 * C3, 4 * C4])
    angle = _range_at([C0, phi], roots,
                      lambda u: (((C4 * u + C3) * u + C2) * u + C1) * u + C0)
    # velocity: roots of the quadratic θ̈ in (0, τ), eq. (62)
    roots = root_candidates([2 * C2, 6 * C3, 12 * C4])
    velocity = _range_at([C1 / tau, omega], roots,
                         lambda u: (((4 * C4 * u + 3 * C3) * u + 2 * C2) * u + C1) / tau)
    # acceleration: endpoints, t* being eq. (63), and the vertex u = −C3/(4 C4), eq. (64)
    with np.errstate(all="ignore"):
        vertex = -C3 / (4.0 * C4)
    acc_end = (2 * C2 + 6 * C3 + 12 * C4) / tau**2   # eq. (63)
    acceleration = _range_at([2 * C2 / tau**2, acc_end], [vertex],
                             lambda u: ((12 * C4 * u + 6 * C3) * u + 2 * C2) / tau**2)
    j0 = 6 * C3 / tau**3
    j1 = (6 * C3 + 24 * C4) / tau**3
    return QuarticExtrema(angle, velocity, acceleration, (np.minimum(j0, j1), np.maximum(j0, j1)))


def extrema(start: StartState, terminal: Terminal, tau: float, limits: JointLimits
            ) -> QuarticExtrema:
    """Exact extreme values of θ, θ̇, θ̈ and the jerk of the quartic over [t_a, t*].

    start, terminal broadcast to a batch shape S; each field of the result is (min, max) of
    shape S. Raises `InputError` on bad input (see `validate_problem`).
    """
    phi_a, omega_a, psi_a, tau = validate_problem(start, tau, limits, terminal)
    phi = np.asarray(terminal.angle, dtype=float)
    omega = np.asarray(terminal.velocity, dtype=float)
    C = np.broadcast_arrays(*_unit_coefficients(phi_a, omega_a, psi_a, phi, omega, tau))
    phi, omega = np.broadcast_arrays(phi, omega, C[0])[:2]
    return _extrema_unit(C, phi, omega, tau)


def _violations(ext: QuarticExtrema, limits: JointLimits, tol: float,
                with_jerk: bool) -> CheckResult:
    fields = [("angle", Violation.ANGLE), ("velocity", Violation.VELOCITY),
              ("acceleration", Violation.ACCELERATION)]
    if with_jerk:
        fields.append(("jerk", Violation.JERK))
    reason = np.zeros(np.shape(ext.angle[0]), dtype=np.int64)
    for name, flag in fields:
        lo, hi = getattr(limits, name)
        vmin, vmax = getattr(ext, name)
        reason |= np.where((vmin < lo - tol) | (vmax > hi + tol), int(flag), 0)
    return CheckResult(reason == 0, reason)


def check(start: StartState, terminal: Terminal, tau: float, limits: JointLimits,
          tol: float = 0.0, with_jerk: bool = False) -> CheckResult:
    """Exact check (60) of the quartics to the terminal states, vectorized: form (a).

    A limit passes when every value lies in [min − tol, max + tol]. The jerk range is
    checked only with `with_jerk` (the paper's quartic has no jerk limit).
    """
    return _violations(extrema(start, terminal, tau, limits), limits, tol, with_jerk)


# --- form (b): the passing set of one terminal variable for the other fixed -----------------

# θ(u) = P(u) + x·B(u), x the free variable (W = ω τ, or φ); B's ascending coefficients:
_BASIS = {"velocity": (0.0, 0.0, 0.0, -1.0, 1.0),   # W (u⁴ − u³): eqs. (95), (96) in ω_k
          "angle": (0.0, 0.0, 0.0, 4.0, -3.0)}      # φ (4u³ − 3u⁴)
# For each derivative order k of θ: (lowest, degree) of the stationarity polynomial
# D = P⁽ᵏ⁺¹⁾B⁽ᵏ⁾ − (P⁽ᵏ⁾ − L) B⁽ᵏ⁺¹⁾ after its known factor u^lowest and the cancelled leading
# term are dropped (docs/trajectory.md); the same for both bases.
_STATIONARY = {0: (2, 4), 1: (1, 3), 2: (0, 2)}
ROUNDING = 1e-12   # relative slack of the x-free checks (a given φ_k, ω_k on its limit)
NEAR_START = {1: 1e-6, 2: 1e-4, 3: 1e-3}   # where H is garbage next to u = 0 (B ~ u^m)
PRUNE_MARGIN = 1e-9   # the compiled path skips an order's roots only when it holds this clearly
SIDE_STEP = 1e-6   # offset of the extra candidates beside a zero of B (degenerate case)
_INTERIOR_ZEROS = {  # zeros of B⁽ᵏ⁾ inside (0, 1): there the constraint does not involve x
    "velocity": {0: (), 1: (0.75,), 2: (0.5,)},
    "angle": {0: (), 1: (), 2: (2.0 / 3.0,)},
}


def _poly_products(P: list[np.ndarray], B: np.ndarray) -> list[np.ndarray]:
    """Coefficients of P(u)·B(u) for a batch polynomial P (list of arrays), constant B."""
    out = [0.0 * P[0] for _ in range(len(P) + len(B) - 1)]
    for i, p in enumerate(P):
        for j, b in enumerate(B):
            if b != 0.0:
                out[i + j] = out[i + j] + b * p
    return out


def _derivative(P: list[np.ndarray]) -> list[np.ndarray]:
    return [i * P[i] for i in range(1, len(P))] or [0.0 * P[0]]


def stationarity_polynomial(P: list[np.ndarray], B: np.ndarray, L: np.ndarray
                            ) -> list[np.ndarray]:
    """All coefficients of D = P′B − (P − L)B′ (the reference for the truncation in tests)."""
    F = list(P)
    F[0] = F[0] - L
    a = _poly_products(_derivative(P), B)
    b = _poly_products(F, npoly.polyder(B))
    n = max(len(a), len(b))
    a += [0.0 * P[0]] * (n - len(a))
    b += [0.0 * P[0]] * (n - len(b))
    return [x - y for x, y in zip(a, b, strict=True)]


@dataclass(frozen=True)
class _Order:
    """Constants of the order-k constraint for one free variable (built once at import)."""

    B: tuple[float, ...]          # coefficients of x in d^kθ/du^k
    D_of_P: np.ndarray            # (degree + 1, 5 − k): stationarity coefficients from P⁽ᵏ⁾
    D_of_L: np.ndarray            # (degree + 1,): their part proportional to the limit L
    endpoint: bool                # B(1) ≠ 0: u = 1 is a candidate binding time
    singular: tuple[float, ...]   # zeros of B in (0, 1] where the constraint is x-free
    zero_order: int               # B(u) ~ b_m u^m as u → 0: m


def _build_orders(free: str) -> tuple[_Order, ...]:
    orders = []
    B = np.array(_BASIS[free])
    for k in range(3):
        lowest, degree = _STATIONARY[k]
        n = 5 - k
        cols = []
        for i in range(n):   # the linear map P ↦ D is read off unit vectors
            unit = [np.zeros(()) for _ in range(n)]
            unit[i] = np.ones(())
            cols.append([float(x) for x in stationarity_polynomial(unit, B, np.zeros(()))])
        D_of_P = np.array(cols).T
        one = [np.zeros(()) for _ in range(n)]
        D_of_L = np.array([float(x) for x in stationarity_polynomial(one, B, np.ones(()))])
        window = slice(lowest, lowest + degree + 1)
        dropped = np.abs(np.delete(D_of_P, window, axis=0)).max()
        assert dropped == 0.0 and np.abs(np.delete(D_of_L, window)).max() == 0.0
        endpoint = npoly.polyval(1.0, B) != 0.0
        singular = _INTERIOR_ZEROS[free][k] + (() if endpoint else (1.0,))
        orders.append(_Order(tuple(B), D_of_P[window], D_of_L[window], endpoint, singular,
                             int(np.nonzero(B)[0][0])))
        B = npoly.polyder(B)
    return tuple(orders)


_ORDERS = {free: _build_orders(free) for free in _BASIS}


def _horner(c, u):
    """Σ c[i] u^i for coefficients c (rows of an array, or floats) and points u."""
    out = c[-1] * u
    for ci in c[-2:0:-1]:
        out = (out + ci) * u
    return out + c[0]


def _matmul_ordered(M: np.ndarray, P: np.ndarray) -> np.ndarray:
    """M @ P over the first axis of P, summed in ascending order (not BLAS: the same rounding
    on every machine, and the same as the compiled kernel's loop)."""
    out = 0.0 + M[:, 0].reshape((-1,) + (1,) * (P.ndim - 1)) * P[0]
    for i in range(1, P.shape[0]):
        out = out + M[:, i].reshape((-1,) + (1,) * (P.ndim - 1)) * P[i]
    return out


def _start_on_limit(P: np.ndarray, order: _Order, L: np.ndarray):
    """The bound at u → 0⁺ where the start value P(0) sits exactly on the limit L.

    There B ~ b_m u^m and H = (L − P(u))/B(u) tends to −P_m/b_m if P_1..P_{m−1} vanish
    (a tangential start), else to ±∞: non-binding, or infeasible when the start moves out
    of the range. Elsewhere (start strictly inside) nothing. Returns lower, upper bounds
    (2, S) (NaN where none) and a feasibility mask (2, S).
    """
    m = order.zero_order
    b_m = order.B[m]
    side = np.array([-1.0, 1.0]).reshape((2,) + (1,) * (P.ndim - 1))
    is_upper = side * b_m > 0.0                      # lower limit & B < 0, or upper & B > 0
    slack = ROUNDING * max(1.0, float(np.max(np.abs(L))))
    on = np.abs(P[0] - L) <= slack                   # (2, S), as in `_bounds_order`
    ok = np.ones(on.shape, dtype=bool)
    undecided = on.copy()
    for j in range(1, m):
        lead = np.where(undecided & (np.abs(P[j]) > slack), P[j], 0.0)
        h_sign = -np.sign(lead) * np.sign(b_m)       # H → h_sign·∞
        ok &= ~((lead != 0.0) & ((is_upper & (h_sign < 0)) | (~is_upper & (h_sign > 0))))
        undecided &= lead == 0.0
    H = np.where(undecided, -P[m] / b_m, np.nan)
    return np.where(is_upper, np.nan, H), np.where(is_upper, H, np.nan), ok


def _bounds_order(P: np.ndarray, order: _Order, limits_k: tuple[float, float]
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Lower bound, upper bound on x and a feasibility mask from the order-k constraint.

    P: (5 − k, S) coefficients of θ⁽ᵏ⁾'s x-free part in u; limits_k: the range of d^kθ/du^k
    (the joint range × τ^k). Every time u in (0, 1] gives a valid half-line for x; the
    binding ones are the stationary points of the bound H(u) = (L − P(u))/B(u) and u = 1,
    so the result is exact when those are among the candidates (closed-form roots of the
    stationarity polynomial; extra candidates only add valid constraints).
    """
    shape = P.shape[1:]
    L = np.array(limits_k).reshape((2,) + (1,) * len(shape))   # (2, 1...) lower, upper limit
    D0 = _matmul_ordered(order.D_of_P, P)                       # (degree + 1, S)
    D = [D0[j] + L * order.D_of_L[j] for j in range(D0.shape[0])]   # each (2, S)
    U = np.stack(root_candidates(D, polish=False))            # (c, 2, S) stationary points
    # Beside a zero r of B, H = (L − P)/B is 0/0-like and rounding makes it garbage; there the
    # binding point is r itself only when the x-free value P(r) sits exactly on the limit.
    # Drop candidates within SIDE_STEP of r and bound from both sides at r ± SIDE_STEP instead
    # (valid constraints always, binding only in that degenerate case, to O(SIDE_STEP)).
    # Likewise beside u = 0 (B ~ u^m) where the start value sits on the limit; the bound
    # there is the exact limit from `_start_on_limit`.
    on = np.abs(P[0] - L) <= ROUNDING * max(1.0, abs(limits_k[0]), abs(limits_k[1]))
    usable = (U > 0.0) & (U <= 1.0)
    if np.any(on):
        usable &= ~(on & (U < NEAR_START[order.zero_order]))
    for r in order.singular:
        usable &= np.abs(U - r) >= SIDE_STEP
    side = np.array([-1.0, 1.0]).reshape((2,) + (1,) * len(shape))
    with np.errstate(all="ignore"):
        Bu = _horner(order.B, U)
        H = (L - _horner(P, U)) / Bu                            # the bound on x at time u
        is_upper = side * Bu > 0.0    # lower limit & B < 0, or upper limit & B > 0
        usable &= np.isfinite(H)
        upper = np.min(np.where(usable & is_upper, H, np.inf), axis=0)
        lower = np.max(np.where(usable & ~is_upper, H, -np.inf), axis=0)
        # fixed times: beside the zeros of B, and t* where B(1) ≠ 0
        fixed = [r + d for r in order.singular for d in (-SIDE_STEP, SIDE_STEP) if r + d < 1.0]
        fixed += [1.0] if order.endpoint else []
        Uc = np.array(fixed)                                    # (c,)
        Pc = _matmul_ordered(Uc[:, None] ** np.arange(P.shape[0]), P)     # (c, S)
        Bc = np.polynomial.polynomial.polyval(Uc, order.B).reshape((1, -1) + (1,) * len(shape))
        Hc = (L[:, None] - Pc[None]) / Bc                       # (2, c, S)
        up_c = side[:, None] * Bc > 0.0
        upper = np.minimum(upper, np.min(np.where(up_c, Hc, np.inf), axis=1))
        lower = np.maximum(lower, np.max(np.where(up_c, -np.inf, Hc), axis=1))
    ok = np.ones(shape, dtype=bool)
    if np.any(on):                  # a start state exactly on this limit (rare)
        s_lo, s_hi, s_ok = _start_on_limit(P, order, L)
        lower = np.fmax(lower, s_lo)
        upper = np.fmin(upper, s_hi)
        ok = s_ok[0] & s_ok[1]
    slack = ROUNDING * max(abs(limits_k[0]), abs(limits_k[1]))
    for r in order.singular:                                   # x-free constraint at u = r
        value = _horner(P, r)   # at u = 1 this is φ_k or ω_k τ, up to rounding
        ok &= (value >= limits_k[0] - slack) & (value <= limits_k[1] + slack)
    return np.maximum(lower[0], lower[1]), np.minimum(upper[0], upper[1]), ok


BACKENDS = ("auto", "numba", "numpy")


@functools.cache
def _numba_installed() -> bool:
    """Whether numba is installed, without importing it (that costs ~0.2 s, so the compiled
    kernel's module is imported on the first compiled call only)."""
    return importlib.util.find_spec("numba") is not None


@functools.cache
def _kernel_tables(free: str) -> tuple:
    """The compiled kernel's module and its constant tables for one free variable."""
    from wambat.trajectory import _reachable_jit
    return _reachable_jit, _reachable_jit.order_tables(_ORDERS[free], NEAR_START, SIDE_STEP)


def _resolve_backend(backend: str) -> str:
    """"auto" → "numba" when numba is installed, else "numpy"; an unknown name raises."""
    if backend not in BACKENDS:
        raise InputError(f"backend = {backend!r} is not one of: {', '.join(BACKENDS)}")
    if backend == "auto":
        return "numba" if _numba_installed() else "numpy"
    if backend == "numba" and not _numba_installed():
        raise InputError("backend = 'numba' needs numba, which is not installed here")
    return backend


def _reachable_numpy(phi_a, omega_a, psi_a, tau: float, limits: JointLimits,
                     given: np.ndarray, free: str) -> IntervalUnion:
    """The reference implementation: whole-array NumPy (every branch, picked by masks)."""
    if free == "velocity":    # x = W = ω τ, given φ
        C = _unit_coefficients(phi_a, omega_a, psi_a, given, 0.0, tau)
    else:                     # x = φ, given ω
        C = _unit_coefficients(phi_a, omega_a, psi_a, 0.0, given, tau)
    P = np.array(np.broadcast_arrays(*C))                     # (5, S)
    shape = P.shape[1:]
    lower = np.full(shape, -np.inf)
    upper = np.full(shape, np.inf)
    ok = np.ones(shape, dtype=bool)
    for k, name in enumerate(("angle", "velocity", "acceleration")):
        lo_k, hi_k = (v * tau**k for v in getattr(limits, name))
        lo, hi, ok_k = _bounds_order(P, _ORDERS[free][k], (lo_k, hi_k))
        lower = np.maximum(lower, lo)
        upper = np.minimum(upper, hi)
        ok &= ok_k
        P = P[1:] * np.arange(1.0, P.shape[0]).reshape((-1,) + (1,) * len(shape))  # d/du
    if free == "velocity":
        lower, upper = lower / tau, upper / tau
    return IntervalUnion.from_bounds(np.where(ok, lower, np.nan), np.where(ok, upper, np.nan))


def _reachable_numba(phi_a, omega_a, psi_a, tau: float, limits: JointLimits,
                     given: np.ndarray, free: str) -> IntervalUnion:
    """The same closed forms as one compiled loop over the states (`_reachable_jit`)."""
    arrays = np.broadcast_arrays(phi_a, omega_a, psi_a, given)
    shape = arrays[0].shape
    flat = [np.ascontiguousarray(a, dtype=np.float64).reshape(-1) for a in arrays]
    lims = np.array([[v * tau**k for v in getattr(limits, name)]
                     for k, name in enumerate(("angle", "velocity", "acceleration"))])
    lo = np.empty(flat[0].shape[0])
    hi = np.empty(flat[0].shape[0])
    jit, tables = _kernel_tables(free)
    jit.reachable_bounds(*flat, float(tau), lims, free == "velocity", *tables, ROUNDING,
                         SIDE_STEP, PRUNE_MARGIN, lo, hi)
    return IntervalUnion(lo.reshape(shape + (1,)), hi.reshape(shape + (1,)))


def _reachable(start: StartState, tau: float, limits: JointLimits, given: np.ndarray,
               free: str, backend: str = "auto") -> IntervalUnion:
    backend = _resolve_backend(backend)
    phi_a, omega_a, psi_a, tau = validate_problem(start, tau, limits)
    given = finite_array("phi" if free == "velocity" else "omega", given)
    run = _reachable_numba if backend == "numba" else _reachable_numpy
    return run(phi_a, omega_a, psi_a, tau, limits, given, free)


def reachable_velocities(start: StartState, tau: float, limits: JointLimits,
                         phi: np.ndarray | float, backend: str = "auto") -> IntervalUnion:
    """For each terminal angle φ_k, the terminal velocities ω_k whose quartic passes (60).

    start and phi broadcast to a batch shape S; returns one interval per element (empty where
    none passes), exact up to rounding: form (b), Section 6 steps 1 and 2(a).
    backend: "numba" (compiled loop over states), "numpy" (the reference) or "auto" (numba
    when it imports); both give the same intervals to rounding.
    """
    return _reachable(start, tau, limits, phi, "velocity", backend)


def reachable_angles(start: StartState, tau: float, limits: JointLimits,
                     omega: np.ndarray | float, backend: str = "auto") -> IntervalUnion:
    """For each terminal velocity ω_k, the terminal angles φ_k whose quartic passes (60).

    backend as in `reachable_velocities`.
    """
    return _reachable(start, tau, limits, omega, "angle", backend)


@dataclass(frozen=True)
class QuarticTrajectory:
    """The quartic (59) of a batch of joints: coefficients (..., 5) in s = t − t_a [s]."""

    coefficients: np.ndarray
    duration: float
    ok: np.ndarray
    reason: np.ndarray

    def sample(self, s: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(angle, velocity, acceleration) at times s (m,) from t_a: shapes batch + (m,)."""
        s = np.asarray(s, dtype=float)
        c = self.coefficients[..., None, :] if s.ndim else self.coefficients
        c0, c1, c2, c3, c4 = (c[..., i] for i in range(5))
        angle = (((c4 * s + c3) * s + c2) * s + c1) * s + c0
        velocity = ((4 * c4 * s + 3 * c3) * s + 2 * c2) * s + c1
        acceleration = (12 * c4 * s + 6 * c3) * s + 2 * c2
        return angle, velocity, acceleration

    def jerk(self, s: np.ndarray | float) -> np.ndarray:
        """Jerk [rad/s³] at times s (m,): shape batch + (m,)."""
        s = np.asarray(s, dtype=float)
        c = self.coefficients[..., None, :] if s.ndim else self.coefficients
        return 24 * c[..., 4] * s + 6 * c[..., 3]


def plan(start: StartState, terminal: Terminal, tau: float, limits: JointLimits,
         tol: float = 0.0) -> QuarticTrajectory:
    """The quartics to the terminal states with their exact check (status in ok/reason)."""
    result = check(start, terminal, tau, limits, tol)
    return QuarticTrajectory(coefficients(start, terminal, float(tau)), float(tau),
                             result.ok, result.reason)


class QuarticGenerator:
    """The paper's generator behind the common `Generator` interface.

    tol: slack [same units as each limit] allowed by `check` and `plan` (default exact).
    """

    name = "quartic"

    def __init__(self, tol: float = 0.0):
        self.tol = float(tol)

    def plan(self, start, terminal, tau, limits) -> QuarticTrajectory:
        return plan(start, terminal, tau, limits, self.tol)

    def check(self, start, terminal, tau, limits) -> CheckResult:
        return check(start, terminal, tau, limits, self.tol)

    def reachable_velocities(self, start, tau, limits, phi) -> IntervalUnion:
        return reachable_velocities(start, tau, limits, phi)

    def reachable_angles(self, start, tau, limits, omega) -> IntervalUnion:
        return reachable_angles(start, tau, limits, omega)


# --- one state at a time: the same check in plain floats (no NumPy call overhead) ----------

def _real_roots_quadratic(a: float, b: float, c: float) -> list[float]:
    """Real roots (and the real part of a complex pair) of a x² + b x + c."""
    if a == 0.0:
        return [-c / b] if b != 0.0 else []
    disc = b * b - 4.0 * a * c
    if disc < 0.0:
        return [-0.5 * b / a]
    q = -0.5 * (b + math.copysign(math.sqrt(disc), b))
    return [q / a, c / q] if q != 0.0 else [0.0]


def _real_roots_cubic(a: float, b: float, c: float, d: float) -> list[float]:
    """Real roots (and the real part of a complex pair) of a x³ + b x² + c x + d."""
    scale = max(abs(b), abs(c), abs(d))
    if abs(a) <= DEGENERATE_LEAD * scale:
        return _real_roots_quadratic(b, c, d)
    b, c, d = b / a, c / a, d / a
    shift = b / 3.0
    mp = (b * shift - c) / 3.0
    half_q = 0.5 * ((2.0 * shift * shift - c) * shift + d)
    delta = half_q * half_q - mp * mp * mp
    if delta > 0.0:
        A = -math.copysign(math.cbrt(abs(half_q) + math.sqrt(delta)), half_q)
        y = A + mp / A if A != 0.0 else 0.0
        return [y - shift, -0.5 * y - shift]
    if mp <= 0.0:
        return [-shift]
    smp = math.sqrt(mp)
    ang = math.acos(max(-1.0, min(1.0, -half_q / (mp * smp)))) / 3.0
    return [2.0 * smp * math.cos(ang - k * 2.0 * math.pi / 3.0) - shift for k in range(3)]


DEGENERATE_LEAD = 1e-8   # as `_roots.DEGENERATE`


def check_one(phi_a: float, omega_a: float, psi_a: float, phi: float, omega: float,
              tau: float, limits: JointLimits, tol: float = 0.0) -> int:
    """`check` of a single state in plain floats: the `Violation` flags (0 = passes).

    No input validation (the caller has validated the start state, τ and the limits once;
    use `check` for user input). Same closed forms as `extrema`; tested to agree with it.
    """
    dphi = phi - phi_a
    w_a, a_a = omega_a * tau, psi_a * tau * tau
    C0, C1, C2 = phi_a, w_a, 0.5 * a_a
    C3 = 4.0 * dphi - (omega + 3.0 * omega_a) * tau - a_a         # eq. (95) × τ³
    C4 = -3.0 * dphi + (omega + 2.0 * omega_a) * tau + 0.5 * a_a  # eq. (96) × τ⁴
    reason = 0
    lo, hi = limits.angle
    values = [phi_a, phi]
    for u in _real_roots_cubic(4.0 * C4, 3.0 * C3, 2.0 * C2, C1):   # eq. (61)
        if 0.0 < u < 1.0:
            values.append((((C4 * u + C3) * u + C2) * u + C1) * u + C0)
    if min(values) < lo - tol or max(values) > hi + tol:
        reason |= int(Violation.ANGLE)
    lo, hi = limits.velocity
    values = [omega_a, omega]
    for u in _real_roots_quadratic(12.0 * C4, 6.0 * C3, 2.0 * C2):   # eq. (62)
        if 0.0 < u < 1.0:
            values.append((((4.0 * C4 * u + 3.0 * C3) * u + 2.0 * C2) * u + C1) / tau)
    if min(values) < lo - tol or max(values) > hi + tol:
        reason |= int(Violation.VELOCITY)
    lo, hi = limits.acceleration
    values = [psi_a, (2.0 * C2 + 6.0 * C3 + 12.0 * C4) / (tau * tau)]   # eq. (63)
    if C4 != 0.0 and 0.0 < -C3 / (4.0 * C4) < 1.0:                     # eq. (64)
        u = -C3 / (4.0 * C4)
        values.append(((12.0 * C4 * u + 6.0 * C3) * u + 2.0 * C2) / (tau * tau))
    if min(values) < lo - tol or max(values) > hi + tol:
        reason |= int(Violation.ACCELERATION)
    return reason
