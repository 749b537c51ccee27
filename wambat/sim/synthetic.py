"""Synthetic incoming flights with noisy measurements, for tests, plots and benchmarks.

A flight is integrated accurately (`wambat.model.flight.simulate_reference` when ω_o is constant;
the same DOP853 tolerances on eq. (35) with ω_o(t) otherwise) and sampled at the camera's
frame times; each position gets N(0, R) noise per coordinate (R = 1.11e-5 m², Appendix D)
and each rotation angle N(0, σ_θ²) noise, wrapped to (-π, π] as a detector reports it.

Launch states follow the paper's throws across a ~4 m field (Section 8, Fig. 4): from
x ∈ [3.2, 3.5] m, y ∈ [-0.7, -0.3] m towards the arm (-x) at 5-8 m/s, 20°-40° above the
horizontal. Spin (Fig. 5): |ω₀| ∈ [8, 15] rad/s for the dumbbell and [5, 12] for the square,
either sign, decaying as ω₀ exp(-t / τ_spin) (τ_spin = 2.5 s makes ω drift roughly linearly,
by about a quarter, over 99 frames); the ping-pong ball's spin is not estimated (Section 8)
and is taken as 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from wambat.model.flight import GRAVITY, acceleration, simulate_reference
from wambat.model.flight.dynamics import REFERENCE_ATOL, REFERENCE_RTOL

__all__ = ["SPIN_DECAY", "SyntheticFlight", "random_launch", "synthetic_flight"]

SPIN_DECAY = 2.5  # τ_spin of ω₀ exp(-t/τ_spin) [s]
_SPIN_RANGE = {"pingpong": (0.0, 0.0), "dumbbell": (8.0, 15.0), "square": (5.0, 12.0)}  # |ω₀|


@dataclass(frozen=True)
class SyntheticFlight:
    """True and measured motion at the frame times t (T,)."""

    t: np.ndarray            # (T,) [s]
    p: np.ndarray            # (T, 2) true position [m]
    v: np.ndarray            # (T, 2) true velocity [m/s]
    theta: np.ndarray        # (T,) true rotation angle, continuous [rad]
    omega: np.ndarray        # (T,) true angular velocity [rad/s]
    z: np.ndarray            # (T, 2) measured position [m]
    angle: np.ndarray        # (T,) measured angle wrapped to (-π, π] [rad]
    e_d: float
    e_m: float


def random_launch(rng: np.random.Generator, object_name: str = "dumbbell"):
    """(p0 (2,), v0 (2,), ω₀) of one throw of "pingpong", "dumbbell" or "square" (docstring)."""
    p0 = np.array([rng.uniform(3.2, 3.5), rng.uniform(-0.7, -0.3)])
    speed, angle = rng.uniform(5.0, 8.0), math.radians(rng.uniform(20.0, 40.0))
    v0 = speed * np.array([-math.cos(angle), math.sin(angle)])
    lo, hi = _SPIN_RANGE.get(object_name, (0.0, 0.0))
    omega0 = rng.uniform(lo, hi) * rng.choice([-1.0, 1.0])
    return p0, v0, float(omega0)


def _integrate_decaying_spin(p0, v0, omega0, tau, e_d, e_m, t, g):
    def rhs(tt, y):
        w = omega0 * math.exp(-tt / tau)
        return np.concatenate([y[2:], acceleration(y[2:], w, e_d, e_m, g)])

    sol = solve_ivp(rhs, (0.0, float(t[-1])), np.concatenate([p0, v0]), method="DOP853",
                    rtol=REFERENCE_RTOL, atol=REFERENCE_ATOL, t_eval=t)
    return sol.y[:2].T, sol.y[2:].T


def synthetic_flight(rng: np.random.Generator, e_d: float, e_m: float, *,
                     n_frames: int = 85, fps: float = 142.0, noise: float = 1.11e-5,
                     angle_sigma: float = math.radians(1.5), object_name: str = "dumbbell",
                     launch=None, spin_decay: float | None = SPIN_DECAY,
                     theta0: float = 0.3, frame_jitter: float = 0.0,
                     g: float = GRAVITY) -> SyntheticFlight:
    """One flight of n_frames frames from t = 0 at `fps` [1/s].

    launch: (p0, v0, ω₀) or None to draw one with `random_launch(rng, object_name)`. spin_decay:
    τ_spin [s] or None for a constant ω₀. frame_jitter: std of frame-time jitter as a
    fraction of the frame period (irregular frames; times stay increasing).
    """
    p0, v0, omega0 = launch if launch is not None else random_launch(rng, object_name)
    p0, v0 = np.asarray(p0, float), np.asarray(v0, float)
    dt = 1.0 / fps
    t = np.arange(n_frames) * dt
    if frame_jitter > 0.0:
        t = t + np.clip(rng.normal(0.0, frame_jitter * dt, n_frames), -0.4 * dt, 0.4 * dt)
        t -= t[0]
    if spin_decay is None or omega0 == 0.0:
        p, v = simulate_reference(p0, v0, omega0, e_d, e_m, t, g=g)
        omega = np.full(n_frames, omega0)
        theta = theta0 + omega0 * t
    else:
        p, v = _integrate_decaying_spin(p0, v0, omega0, spin_decay, e_d, e_m, t, g)
        omega = omega0 * np.exp(-t / spin_decay)
        theta = theta0 + omega0 * spin_decay * (1.0 - np.exp(-t / spin_decay))
    z = p + rng.normal(0.0, math.sqrt(noise), p.shape)
    angle = np.angle(np.exp(1j * (theta + rng.normal(0.0, angle_sigma, n_frames))))
    return SyntheticFlight(t=t, p=p, v=v, theta=theta, omega=omega, z=z, angle=angle,
                           e_d=float(e_d), e_m=float(e_m))
