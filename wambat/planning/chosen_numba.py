"""The chosen state's trajectory and stop checks in one compiled call (numba, cache=True).

After the search, `Planner._plan_from` checks the chosen state ξ = (φ1, φ2, ω1, ω2) at t*:
that J2 and J1 can stop from the ends of their quartics (`stopping.stoppable_choice`'s first
test, α* in closed form), each joint's quartic (59) against Φ, Ω, Ψ by the exact extrema
(61)-(64) (`wambat.trajectory.quartic.check_one`), the stop again from the quartic sampled at
τ and the swing's jerk (`stopping.check_stop`). Each of those is a handful of floating-point
operations behind several Python calls; `verdict` runs them all in plain floats, in the
references' formulas and order, says the first that fails (0: all pass) and gives the
quartics' coefficients. The planner
runs the Python references whenever a check fails (for their messages and the fallback
choices), so a failure here is never reported unchecked; the tests compare every verdict
with the references on random and boundary states (`tests/planning/test_chosen_numba.py`).

Stages (`verdict`'s return): 0 all pass, 1 the choice's stop (J2, then J1, from α*), 2 J1's
quartic, 3 J2's quartic, 4 the stop from the sampled end state, 5 the swing's jerk.
Units: rad, rad/s, rad/s², rad/s³, s.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from wambat.trajectory.follow_through_numba import joint_table

__all__ = ["STAGES", "verdict"]

STAGES = {0: "passes", 1: "the choice cannot stop", 2: "J1's quartic", 3: "J2's quartic",
          4: "the stop from the swing's end", 5: "the swing's jerk"}
DEGENERATE_LEAD = 1e-8   # as `wambat.trajectory.quartic.generator.DEGENERATE_LEAD`
STOP_TOL = 1e-9          # as `wambat.trajectory.follow_through.TOL`


@njit(cache=True, error_model="numpy")
def _quadratic_roots(a, b, c, out, k):
    """Real roots of a x² + b x + c (the real part of a complex pair) written from out[k];
    returns the new count (`generator._real_roots_quadratic`)."""
    if a == 0.0:
        if b != 0.0:
            out[k] = -c / b
            return k + 1
        return k
    disc = b * b - 4.0 * a * c
    if disc < 0.0:
        out[k] = -0.5 * b / a
        return k + 1
    q = -0.5 * (b + math.copysign(math.sqrt(disc), b))
    if q != 0.0:
        out[k], out[k + 1] = q / a, c / q
        return k + 2
    out[k] = 0.0
    return k + 1


@njit(cache=True, error_model="numpy")
def _cubic_roots(a, b, c, d, out):
    """Real roots of a x³ + b x² + c x + d (`generator._real_roots_cubic`); their count."""
    scale = max(abs(b), abs(c), abs(d))
    if abs(a) <= DEGENERATE_LEAD * scale:
        return _quadratic_roots(b, c, d, out, 0)
    b, c, d = b / a, c / a, d / a
    shift = b / 3.0
    mp = (b * shift - c) / 3.0
    half_q = 0.5 * ((2.0 * shift * shift - c) * shift + d)
    delta = half_q * half_q - mp * mp * mp
    if delta > 0.0:
        A = -math.copysign(np.cbrt(abs(half_q) + math.sqrt(delta)), half_q)
        y = A + mp / A if A != 0.0 else 0.0
        out[0], out[1] = y - shift, -0.5 * y - shift
        return 2
    if mp <= 0.0:
        out[0] = -shift
        return 1
    smp = math.sqrt(mp)
    ang = math.acos(max(-1.0, min(1.0, -half_q / (mp * smp)))) / 3.0
    for k in range(3):
        out[k] = 2.0 * smp * math.cos(ang - k * 2.0 * math.pi / 3.0) - shift
    return 3


@njit(cache=True, error_model="numpy")
def quartic_flags(phi_a, omega_a, psi_a, phi, omega, tau, L, tol):
    """`check_one`'s `Violation` flags (1 angle, 2 velocity, 4 acceleration) of the quartic
    (59) from (φ_a, ω_a, ψ_a) to (φ, ω) over τ; L (4, 2) the joint's angle, velocity,
    acceleration, jerk ranges. Eqs. (92)-(96), extrema (61)-(64)."""
    roots = np.empty(3)
    dphi = phi - phi_a
    w_a, a_a = omega_a * tau, psi_a * tau * tau
    C0, C1, C2 = phi_a, w_a, 0.5 * a_a
    C3 = 4.0 * dphi - (omega + 3.0 * omega_a) * tau - a_a         # eq. (95) × τ³
    C4 = -3.0 * dphi + (omega + 2.0 * omega_a) * tau + 0.5 * a_a  # eq. (96) × τ⁴
    reason = 0
    lo, hi = min(phi_a, phi), max(phi_a, phi)
    for i in range(_cubic_roots(4.0 * C4, 3.0 * C3, 2.0 * C2, C1, roots)):   # eq. (61)
        u = roots[i]
        if 0.0 < u < 1.0:
            x = (((C4 * u + C3) * u + C2) * u + C1) * u + C0
            lo, hi = min(lo, x), max(hi, x)
    if lo < L[0, 0] - tol or hi > L[0, 1] + tol:
        reason |= 1
    lo, hi = min(omega_a, omega), max(omega_a, omega)
    for i in range(_quadratic_roots(12.0 * C4, 6.0 * C3, 2.0 * C2, roots, 0)):  # eq. (62)
        u = roots[i]
        if 0.0 < u < 1.0:
            x = (((4.0 * C4 * u + 3.0 * C3) * u + 2.0 * C2) * u + C1) / tau
            lo, hi = min(lo, x), max(hi, x)
    if lo < L[1, 0] - tol or hi > L[1, 1] + tol:
        reason |= 2
    end = (2.0 * C2 + 6.0 * C3 + 12.0 * C4) / (tau * tau)            # eq. (63)
    lo, hi = min(psi_a, end), max(psi_a, end)
    if C4 != 0.0 and 0.0 < -C3 / (4.0 * C4) < 1.0:                   # eq. (64)
        u = -C3 / (4.0 * C4)
        x = ((12.0 * C4 * u + 6.0 * C3) * u + 2.0 * C2) / (tau * tau)
        lo, hi = min(lo, x), max(hi, x)
    if lo < L[2, 0] - tol or hi > L[2, 1] + tol:
        reason |= 4
    return reason


@njit(cache=True, error_model="numpy")
def _advance(theta, omega, alpha, jerk, t):
    """State after time t of constant jerk (`follow_through._advance`)."""
    return (theta + t * (omega + t * (0.5 * alpha + t * jerk / 6.0)),
            omega + t * (alpha + 0.5 * t * jerk), alpha + t * jerk)


@njit(cache=True, error_model="numpy")
def stop_code(theta, omega, alpha, A, J, L, lo, hi):
    """`follow_through.scalar_reason`'s code (0 stops, 1 α outside Ψ, 2 the velocity leaves
    Ω, 3 the angle leaves [lo, hi], 4 not finite) of the time-optimal jerk-limited stop from
    (θ, ω, α) with magnitudes A, J; L (4, 2) the joint's ranges. The stop's phases are the
    law's own compiled table (`follow_through_numba.joint_table`)."""
    if not (math.isfinite(theta) and math.isfinite(omega) and math.isfinite(alpha)):
        return 4
    breaks, starts, jerks = np.empty(4), np.empty((4, 3)), np.empty(3)
    joint_table(theta, omega, alpha, A, J, breaks, starts, jerks)
    stop, j1 = starts[3, 0], jerks[0]
    v1 = omega + alpha * abs(alpha) / (2.0 * J)               # `scalar_phases`' direction
    sigma = -1.0 if v1 < 0.0 else 1.0
    w, a = sigma * omega, sigma * alpha
    bump = sigma * (w + a * a / (2.0 * J)) if a > 0.0 else omega
    v_lo, v_hi = min(omega, 0.0, bump), max(omega, 0.0, bump)
    turn = theta
    if a > 0.0 and w < 0.0:
        t0 = (a - math.sqrt(max(a * a + 2.0 * J * w, 0.0))) / J
        turn = _advance(theta, omega, alpha, j1, t0)[0]
    a_lo, a_hi = min(theta, stop, turn), max(theta, stop, turn)
    code = 0
    if not (a_lo >= lo - STOP_TOL and a_hi <= hi + STOP_TOL):
        code = 3
    if not (v_lo >= L[1, 0] - STOP_TOL and v_hi <= L[1, 1] + STOP_TOL):
        code = 2
    if not (L[2, 0] - STOP_TOL <= alpha <= L[2, 1] + STOP_TOL):
        code = 1
    if not (math.isfinite(stop) and math.isfinite(breaks[3])):
        code = 4
    return code


@njit(cache=True, error_model="numpy")
def alpha_star(theta_a, omega_a, psi_a, tau, phi, omega):
    """α* of the quartic (59) at t* (`stopping._alpha_star`): α_a + (6Eτ − 12D)/τ²."""
    D = phi - theta_a - omega_a * tau - 0.5 * psi_a * tau * tau
    E = omega - omega_a - psi_a * tau
    return psi_a + (6.0 * E * tau - 12.0 * D) / (tau * tau)


@njit(cache=True, error_model="numpy")
def _coefficients(theta_a, omega_a, psi_a, phi, omega, tau, out):
    """c0..c4 of the quartic (59) in s = t − t_a, eqs. (92)-(96), into out (5,), in the
    operations of `wambat.trajectory.quartic.coefficients` (τ³, τ⁴ by pow, as Python's)."""
    dphi = phi - theta_a
    a_a = psi_a * tau * tau
    C3 = 4.0 * dphi - (omega + 3.0 * omega_a) * tau - a_a            # eq. (95) × τ³
    C4 = -3.0 * dphi + (omega + 2.0 * omega_a) * tau + 0.5 * a_a     # eq. (96) × τ⁴
    out[0], out[1], out[2] = theta_a, omega_a, 0.5 * psi_a
    out[3], out[4] = C3 / math.pow(tau, 3.0), C4 / math.pow(tau, 4.0)


@njit(cache=True, error_model="numpy")
def _verdict(start, phi, omega, tau, plan_L, stop_L, ranges, AJ, tol, with_choice, coef):
    if with_choice:                        # `stoppable_choice`: J2, then J1, from α*
        for k in (1, 0):
            a = alpha_star(start[k, 0], start[k, 1], start[k, 2], tau, phi[k], omega[k])
            if stop_code(phi[k], omega[k], a, AJ[k, 0], AJ[k, 1], stop_L[k], ranges[k, 0],
                         ranges[k, 1]) != 0:
                return 1
    for k in range(2):                     # the quartics' check (60)-(64)
        if quartic_flags(start[k, 0], start[k, 1], start[k, 2], phi[k], omega[k], tau,
                         plan_L[k], tol) != 0:
            return 2 + k
    jerk_bad = False
    for k in range(2):                     # `check_stop`: the quartic sampled at τ
        _coefficients(start[k, 0], start[k, 1], start[k, 2], phi[k], omega[k], tau, coef[k])
        c0, c1, c2, c3, c4 = coef[k, 0], coef[k, 1], coef[k, 2], coef[k, 3], coef[k, 4]
        s = tau
        th = (((c4 * s + c3) * s + c2) * s + c1) * s + c0
        om = ((4 * c4 * s + 3 * c3) * s + 2 * c2) * s + c1
        al = (12 * c4 * s + 6 * c3) * s + 2 * c2
        if stop_code(th, om, al, AJ[k, 0], AJ[k, 1], stop_L[k], ranges[k, 0],
                     ranges[k, 1]) != 0:
            return 4
        j0, j1 = 6 * c3, 24 * c4 * s + 6 * c3   # the jerk is linear: its ends are extremes
        lo, hi = min(j0, j1), max(j0, j1)
        if not (lo >= stop_L[k, 3, 0] - STOP_TOL and hi <= stop_L[k, 3, 1] + STOP_TOL):
            jerk_bad = True
    return 5 if jerk_bad else 0


def verdict(start: np.ndarray, phi: np.ndarray, omega: np.ndarray, tau: float,
            plan_limits: np.ndarray, stop_limits: np.ndarray, ranges: np.ndarray,
            magnitudes: np.ndarray, tol: float, with_choice: bool = True
            ) -> tuple[int, np.ndarray]:
    """(the first failing stage of the chosen state's checks (module docstring; 0: all
    pass), both quartics' coefficients c0..c4 (2, 5) of eq. (59) in s = t − t_a, equal to
    `wambat.trajectory.quartic.coefficients`' — NaN unless stage 4 was reached).

    start (2, 3): each joint's (θ, ω, α) at t_a; phi, omega (2,) the batting state; τ [s];
    plan_limits (2, 4, 2) the quartics' angle, velocity, acceleration, jerk ranges,
    stop_limits (2, 4, 2) the stop's (the arm's), ranges (2, 2) the joint stops the stop
    keeps within, magnitudes (2, 2) each joint's (A, J) (`follow_through.magnitudes`); tol
    the generator's slack; with_choice=False skips stage 1."""
    coef = np.full((2, 5), np.nan)
    stage = _verdict(start, phi, omega, float(tau), plan_limits, stop_limits, ranges,
                     magnitudes, float(tol), bool(with_choice), coef)
    return int(stage), coef
