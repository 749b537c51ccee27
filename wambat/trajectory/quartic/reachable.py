"""The quartic's reachable sets, form (b) of `wambat.trajectory.quartic` (eqs. (60)-(64)).

For fixed φ_k the quartic (59) is affine in ω_k (and the reverse), so each range constraint at
each time is a half-line in the free variable and the passing set is one interval: [sup of the
lower bounds, inf of the upper bounds] over t. The binding times are the stationary points of a
bound as a function of time — roots of a quartic (angle), a cubic (velocity) and a quadratic
(acceleration) in closed form — plus t* and the times where the constraint does not involve the
free variable; derivation in docs/trajectory.md. Two backends give the same intervals to
rounding: whole-array NumPy (the reference) and one compiled loop over states
(`_reachable_jit`, numba). The public entry points are `quartic.reachable_velocities` and
`quartic.reachable_angles`.
"""

from __future__ import annotations

import functools
import importlib.util
import math
from dataclasses import dataclass
from typing import cast

import numpy as np
from numpy.polynomial import polynomial as npoly

from wambat.errors import InputError
from wambat.trajectory.base import JointLimits, StartState, _validated_limits, validate_problem
from wambat.trajectory.intervals import IntervalUnion
from wambat.trajectory.roots import root_candidates
from wambat.validate import batch_size, choice, finite_array, positive

__all__ = ["BACKENDS", "reachable_angles", "reachable_velocities", "resolve_backend",
           "unit_coefficients"]


def unit_coefficients(phi_a, omega_a, psi_a, phi, omega, tau) -> tuple[np.ndarray, ...]:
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
    from wambat.trajectory.quartic import reachable_numba as _reachable_jit
    return _reachable_jit, _reachable_jit.order_tables(_ORDERS[free], NEAR_START, SIDE_STEP)


def resolve_backend(backend: str) -> str:
    """"auto" → "numba" when numba is installed, else "numpy"; an unknown name raises."""
    if choice("backend", backend, BACKENDS) == "auto":
        return "numba" if _numba_installed() else "numpy"
    if backend == "numba" and not _numba_installed():
        raise InputError("backend = 'numba' needs numba, which is not installed here")
    return backend


def _reachable_numpy(phi_a, omega_a, psi_a, tau: float, limits: JointLimits,
                     given: np.ndarray, free: str) -> IntervalUnion:
    """The reference implementation: whole-array NumPy (every branch, picked by masks)."""
    if free == "velocity":    # x = W = ω τ, given φ
        C = unit_coefficients(phi_a, omega_a, psi_a, given, 0.0, tau)
    else:                     # x = φ, given ω
        C = unit_coefficients(phi_a, omega_a, psi_a, 0.0, given, tau)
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
    flat = [np.ascontiguousarray(a, dtype=np.float64).reshape(-1) for a in arrays]
    return _run_kernel(flat, tau, limits, free, arrays[0].shape)


def _run_kernel(flat: list[np.ndarray], tau: float, limits: JointLimits, free: str,
                shape: tuple[int, ...]) -> IntervalUnion:
    """`_reachable_jit.reachable_bounds` on the checked 1-d float arrays (φ_a, ω_a, ψ_a,
    given), the intervals in the batch shape."""
    (a0, a1), (v0, v1), (s0, s1) = limits.angle, limits.velocity, limits.acceleration
    lims = np.array([[a0, a1], [v0 * tau, v1 * tau], [s0 * tau**2, s1 * tau**2]], dtype=float)
    lo = np.empty(flat[0].shape[0])
    hi = np.empty(flat[0].shape[0])
    jit, tables = _kernel_tables(free)
    jit.reachable_bounds(*flat, float(tau), lims, free == "velocity", *tables, ROUNDING,
                         SIDE_STEP, PRUNE_MARGIN, lo, hi)
    return IntervalUnion(lo.reshape(shape + (1,)), hi.reshape(shape + (1,)))


_FLOAT64 = np.dtype(np.float64)


def _plain_inputs(start: StartState, given: object) -> list[np.ndarray] | None:
    """[φ_a, ω_a, ψ_a, given] when all four are 1-d C-contiguous float64 arrays of one
    length (the planner's batch call), else None."""
    arrays = [start.angle, start.velocity, start.acceleration, given]
    n = arrays[3].shape[0] if type(arrays[3]) is np.ndarray and arrays[3].ndim == 1 else -1
    for a in arrays:
        if not (type(a) is np.ndarray and a.dtype == _FLOAT64 and a.ndim == 1
                and a.shape[0] == n and a.flags.c_contiguous):
            return None
    return cast("list[np.ndarray]", arrays)     # each one checked above


def _reachable(start: StartState, tau: float, limits: JointLimits, given: np.ndarray | float,
               free: str, backend: str = "auto") -> IntervalUnion:
    backend = resolve_backend(backend)
    if backend == "numba":
        # the planner's batch call: its input checks in one compiled pass; anything else,
        # or inputs that fail, go through `validate_problem` and `finite_array` (which
        # raise naming the value)
        flat = _plain_inputs(start, given)
        if flat is not None:
            tau_s = positive("tau", tau)
            _validated_limits(limits)
            jit, _ = _kernel_tables(free)
            ranges = [float(v) for v in (*limits.angle, *limits.velocity,
                                         *limits.acceleration)]    # one compiled signature
            if jit.inputs_within(*flat, *ranges):
                return _run_kernel(flat, tau_s, limits, free, flat[0].shape)
    phi_a, omega_a, psi_a, tau = validate_problem(start, tau, limits)
    name = "phi" if free == "velocity" else "omega"
    given = finite_array(name, given)
    try:
        shape = np.broadcast_shapes(phi_a.shape, given.shape)
    except ValueError as err:
        raise InputError(f"the start's shape {phi_a.shape} and {name}'s {given.shape} do not "
                         "broadcast") from err
    batch_size(f"the start and {name} batch", math.prod(shape))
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
