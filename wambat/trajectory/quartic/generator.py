"""The paper's trajectory generator: the quartic (59) with its exact range checks (60)-(64).

Joint k switches at t_a from its current trajectory to

    θ(t) = c0 + c1 s + c2 s² + c3 s³ + c4 s⁴,  s = t − t_a ∈ [0, τ],       eq. (59)

continuous in angle, velocity and acceleration at t_a and reaching (φ_k, ω_k) at t* = t_a + τ;
the coefficients are eqs. (92)-(96) (re-derived; the printed (95), (96) are right).

Two exact checks of eq. (60), θ ∈ Φ, θ̇ ∈ Ω, θ̈ ∈ Ψ on [t_a, t*]:

(a) `extrema` / `check`: the extreme values of θ, θ̇, θ̈ over [0, τ] from the endpoints and the
    real roots in (0, τ) of the cubic θ̇ (97) and the quadratic θ̈ (eqs. (61), (62)) and the
    vertex of θ̈ (eq. (64)), all in closed form (`wambat.trajectory.roots`);
(b) `reachable_velocities` / `reachable_angles`: for fixed φ_k the trajectory is affine in
    ω_k, so each constraint at each time is a half-line in ω_k and the passing set is one
    interval, [sup of lower bounds, inf of upper bounds] over t. The binding times are the
    stationary points of the bound as a function of time — roots of a quartic (angle), a
    cubic (velocity) and a quadratic (acceleration) in closed form — plus t* and the times
    where the constraint does not depend on ω_k. See docs/trajectory.md for the derivation.
The same holds with the roles of φ_k and ω_k exchanged. Form (b) lives in
`wambat.trajectory.quartic.reachable` and is re-exported here.

Times are scaled to u = s/τ ∈ [0, 1] inside; C_i = c_i τ^i.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wambat.trajectory.base import (
    CheckResult,
    JointLimits,
    StartState,
    Terminal,
    Violation,
    validate_problem,
)
from wambat.trajectory.intervals import IntervalUnion
from wambat.trajectory.quartic.reachable import (
    BACKENDS,
    reachable_angles,
    reachable_velocities,
    resolve_backend,
    unit_coefficients,
)
from wambat.trajectory.roots import root_candidates
from wambat.validate import non_negative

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
    "resolve_backend",
]


def coefficients(start: StartState, terminal: Terminal, tau: float) -> np.ndarray:
    """(..., 5) coefficients c0..c4 of eq. (59) in s = t − t_a [rad/s^i], eqs. (92)-(96)."""
    phi_a, omega_a, psi_a = start.arrays()
    C = unit_coefficients(phi_a, omega_a, psi_a, np.asarray(terminal.angle, float),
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
    C = np.broadcast_arrays(*unit_coefficients(phi_a, omega_a, psi_a, phi, omega, tau))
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

    def __init__(self, tol: float = 0.0) -> None:
        self.tol = non_negative("tol", tol)

    def plan(self, start: StartState, terminal: Terminal, tau: float,
             limits: JointLimits) -> QuarticTrajectory:
        return plan(start, terminal, tau, limits, self.tol)

    def check(self, start: StartState, terminal: Terminal, tau: float,
              limits: JointLimits) -> CheckResult:
        return check(start, terminal, tau, limits, self.tol)

    def reachable_velocities(self, start: StartState, tau: float, limits: JointLimits,
                             phi: np.ndarray | float) -> IntervalUnion:
        return reachable_velocities(start, tau, limits, phi)

    def reachable_angles(self, start: StartState, tau: float, limits: JointLimits,
                         omega: np.ndarray | float) -> IntervalUnion:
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
