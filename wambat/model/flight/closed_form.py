"""Closed-form flight predictions: gravity only (eq. 32) and the paper's drag + Magnus
approximation of Appendix C (eqs. 76-87).

Appendix C replaces v by the gravity-only velocity ṽ(t) = (a, b(t)), a = v_ox⁽⁰⁾,
b(t) = v_oy⁽⁰⁾ - g t (eq. 76) on the right of (35), which makes it integrable (eq. 77).
With s = ‖ṽ‖ = √(a² + b²) and L(b) = ln(b + s), the antiderivatives are
  α₁ = -(b s + a² L) / (2g)                                      # eq. (78)
  α₂ = -s³ / (3g)                                                # eq. (79)
  α₃ = (s - b L) / g                                             # eq. (83)
  α₄ = -(b s (5a²/8 + b²/4) + 3a⁴ L / 8) / g                     # eq. (84)
and v(t) (80) with C₁, C₂ (81, 82), p(t) (85) with D₁, D₂ (86, 87).

Numerics. The code evaluates the *differences* α(t) - α(0) that C₁, C₂, D₁, D₂ produce, so
t = 0 returns the initial state exactly. The logarithm L(b) = ln(b + s) loses everything to
cancellation on steep descents (b < 0, |a| ≪ |b|, b + s → 0) and is -∞ at a = 0, b < 0. It is
replaced by asinh(b/|a|) = L(b) - ln|a|: the constant ln|a| drops out of v and p (it only
shifts α₁, α₂ by constants and α₃ by a term linear in t, which C₁, D₁ cancel), and every
occurrence of L is multiplied by a² or a⁴, so at a = 0 those terms vanish (a² asinh(b/|a|) → 0).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from wambat.model.flight._inputs import FlightInputs, flight_inputs
from wambat.model.flight.dynamics import GRAVITY
from wambat.validate import batch_size, time_axis

__all__ = ["closed_form", "closed_form_eval", "gravity_only", "gravity_only_eval"]

_TINY_VX = 1e-100  # |a| below this is treated as 0 in asinh(b/|a|) (a² L then underflows to 0)


def _times(t: ArrayLike, batch: tuple[int, ...]) -> np.ndarray:
    """`validate.time_axis`, and the output batch × T within `validate.MAX_BATCH`."""
    t = time_axis("t", t, batch)
    batch_size("the flight's batch x times", math.prod(np.broadcast_shapes(batch + (1,),
                                                                            t.shape)))
    return t


def _expand(x: np.ndarray) -> np.ndarray:
    """batch → batch + (1,), to broadcast against times (..., T)."""
    return np.asarray(x)[..., None]


def gravity_only_eval(fi: FlightInputs, t: np.ndarray, g: float = GRAVITY
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (31), (32) without validation; see `gravity_only`."""
    px, py = _expand(fi.p0[..., 0]), _expand(fi.p0[..., 1])
    vx, vy = _expand(fi.v0[..., 0]), _expand(fi.v0[..., 1])
    p = np.stack(np.broadcast_arrays(px + vx * t, py + vy * t - 0.5 * g * t * t), axis=-1)
    v = np.stack(np.broadcast_arrays(vx + 0.0 * t, vy - g * t), axis=-1)  # eq. (31)
    return p, v


def gravity_only(p0: ArrayLike, v0: ArrayLike, omega: ArrayLike, e_d: ArrayLike,
                 e_m: ArrayLike, t: ArrayLike, g: float = GRAVITY) -> tuple[np.ndarray, np.ndarray]:
    """Gravity-only trajectory, eqs. (31), (32); omega, e_d, e_m are accepted and ignored.

    p0, v0: (..., 2); t: (T,) or broadcastable to (..., T), t ≥ 0 [s].
    Returns p, v of shape (..., T, 2).
    """
    fi = flight_inputs(p0, v0, omega, e_d, e_m)
    return gravity_only_eval(fi, _times(t, fi.batch), g)


def _a2_log(aa: np.ndarray, abs_a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a² (ln(b + √(a²+b²)) - ln|a|) = a² asinh(b/|a|), finite for every a (0 at a = 0)."""
    return aa * np.arcsinh(b / np.maximum(abs_a, _TINY_VX))


def closed_form_eval(fi: FlightInputs, t: np.ndarray, g: float = GRAVITY
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Appendix C without validation; see `closed_form`."""
    a = _expand(fi.v0[..., 0])  # v_ox⁽⁰⁾, (..., 1)
    b0 = _expand(fi.v0[..., 1])  # v_oy⁽⁰⁾
    e_d, k = _expand(fi.e_d), _expand(fi.e_m * fi.omega)  # k = e_m ω
    aa, abs_a = a * a, np.abs(a)
    b = b0 - g * t  # ṽ_oy, eq. (76), (..., T)
    s, s0 = np.hypot(a, b), np.hypot(a, b0)  # ‖ṽ‖ at t and at 0
    aaL, aaL0 = _a2_log(aa, abs_a, b), _a2_log(aa, abs_a, b0)  # a² L, up to a constant

    # ∫₀ᵗ ‖ṽ‖ = α₁(t) - α₁(0) and ∫₀ᵗ ṽ_y ‖ṽ‖ = α₂(t) - α₂(0)          eqs. (78), (79)
    int_s = -((b * s - b0 * s0) + (aaL - aaL0)) / (2.0 * g)
    int_bs = -(s**3 - s0**3) / (3.0 * g)
    # ∫₀ᵗ∫₀^τ ‖ṽ‖ = G(t) - G(0) - α₁(0) t with G = -(α₂ + a² α₃)/(2g)    eqs. (83), (86)
    a2_alpha3 = (aa * s - b * aaL) / g  # a² α₃ up to a term linear in t (cancels)
    a2_alpha3_0 = (aa * s0 - b0 * aaL0) / g
    alpha1_0 = -(b0 * s0 + aaL0) / (2.0 * g)
    dint_s = (-((-(s**3 - s0**3) / (3.0 * g)) + (a2_alpha3 - a2_alpha3_0)) / (2.0 * g)
              - alpha1_0 * t)
    # ∫₀ᵗ∫₀^τ ṽ_y ‖ṽ‖ = -(α₄(t) - α₄(0))/(3g) - α₂(0) t                 eqs. (84), (87)
    alpha4 = -(b * s * (0.625 * aa + 0.25 * b * b) + 0.375 * aa * aaL) / g
    alpha4_0 = -(b0 * s0 * (0.625 * aa + 0.25 * b0 * b0) + 0.375 * aa * aaL0) / g
    dint_bs = -(alpha4 - alpha4_0) / (3.0 * g) + (s0**3 / (3.0 * g)) * t

    tt = t * t
    vx = a - e_d * a * int_s + k * (0.5 * g * tt - b0 * t)  # eq. (80), (81)
    vy = b0 - e_d * int_bs + (k * a - g) * t  # eq. (80), (82)
    px0, py0 = _expand(fi.p0[..., 0]), _expand(fi.p0[..., 1])
    px = px0 + a * t - e_d * a * dint_s + k * (g * tt * t / 6.0 - 0.5 * b0 * tt)  # eq. (85), (86)
    py = py0 + b0 * t - e_d * dint_bs + 0.5 * (k * a - g) * tt  # eq. (85), (87)
    p = np.stack(np.broadcast_arrays(px, py), axis=-1)
    v = np.stack(np.broadcast_arrays(vx, vy), axis=-1)
    return p, v


def closed_form(p0: ArrayLike, v0: ArrayLike, omega: ArrayLike, e_d: ArrayLike,
                e_m: ArrayLike, t: ArrayLike, g: float = GRAVITY) -> tuple[np.ndarray, np.ndarray]:
    """The paper's closed-form flight approximation, eqs. (80) and (85) of Appendix C.

    p0, v0: (..., 2) start state [m, m/s]; omega [rad/s], e_d, e_m: broadcastable to (...);
    t: (T,) or broadcastable to (..., T), t ≥ 0 [s] from the start state.
    Returns p, v of shape (..., T, 2). Exact at t = 0; error O(t³) in p, O(t²) in v.
    """
    fi = flight_inputs(p0, v0, omega, e_d, e_m)
    return closed_form_eval(fi, _times(t, fi.batch), g)
