"""Contact velocity before the impact and body velocities after it (Section 2.1).

eq. (2): v = u_o - u_b = v_o + omega_o r_o_perp - v_b - omega_b r_b_perp;
eqs. (1), (6), (7): the object gains I / m_o and (r_o x I) / sigma_o, the bat loses
I / m_b and (r_b x I) / sigma_b. All functions are vectorized over leading axes:
velocities (..., 2) [m/s], angular velocities (...) [rad/s], r (..., 2) [m],
impulses (..., 2) [N s], masses [kg], moments of inertia [kg m^2].
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from wambat.model.impact.inertia import perp

__all__ = [
    "bat_after",
    "contact_velocity",
    "cross",
    "kinetic_energy",
    "object_after",
    "point_velocity",
]


def cross(r: ArrayLike, I: ArrayLike) -> np.ndarray:
    """Planar cross product r x I = r_x I_y - r_y I_x: (..., 2), (..., 2) -> (...)."""
    r, I = np.asarray(r, dtype=float), np.asarray(I, dtype=float)
    return r[..., 0] * I[..., 1] - r[..., 1] * I[..., 0]


def point_velocity(v: ArrayLike, omega: ArrayLike, r: ArrayLike) -> np.ndarray:
    """Velocity v + omega r_perp of the body point at r from the centre of mass: (..., 2)."""
    return np.asarray(v, dtype=float) + np.asarray(omega, dtype=float)[..., None] * perp(r)


def contact_velocity(v_o: ArrayLike, omega_o: ArrayLike, r_o: ArrayLike, v_b: ArrayLike,
                     omega_b: ArrayLike, r_b: ArrayLike) -> np.ndarray:
    """Pre-impact contact velocity v = u_o - u_b of eq. (2): (..., 2) [m/s]."""
    return point_velocity(v_o, omega_o, r_o) - point_velocity(v_b, omega_b, r_b)  # eq. (2)


def object_after(v_o: ArrayLike, omega_o: ArrayLike, m_o: ArrayLike, sigma_o: ArrayLike,
                 r_o: ArrayLike, impulse: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Post-impact object velocity and angular velocity, eqs. (6), (7).

    Returns (v_o^+ (..., 2) [m/s], omega_o^+ (...) [rad/s]).
    """
    impulse = np.asarray(impulse, dtype=float)
    v_plus = np.asarray(v_o, dtype=float) + impulse / np.asarray(m_o, dtype=float)[..., None]
    omega_plus = np.asarray(omega_o, dtype=float) + cross(r_o, impulse) / np.asarray(sigma_o)
    return v_plus, omega_plus  # eqs. (6), (7)


def bat_after(v_b: ArrayLike, omega_b: ArrayLike, m_b: ArrayLike, sigma_b: ArrayLike,
              r_b: ArrayLike, impulse: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Post-impact velocity and angular velocity of a free bat, eq. (1) (impulse -I)."""
    impulse = np.asarray(impulse, dtype=float)
    v_plus = np.asarray(v_b, dtype=float) - impulse / np.asarray(m_b, dtype=float)[..., None]
    omega_plus = np.asarray(omega_b, dtype=float) - cross(r_b, impulse) / np.asarray(sigma_b)
    return v_plus, omega_plus  # eq. (1)


def kinetic_energy(m: ArrayLike, sigma: ArrayLike, v: ArrayLike, omega: ArrayLike) -> np.ndarray:
    """Kinetic energy 1/2 m |v|^2 + 1/2 sigma omega^2 of a planar rigid body: (...) [J]."""
    v = np.asarray(v, dtype=float)
    return 0.5 * np.asarray(m) * np.sum(v * v, axis=-1) + 0.5 * np.asarray(sigma) * np.square(omega)
