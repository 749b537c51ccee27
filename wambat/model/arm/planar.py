"""Closed forms of the planar two-link arm with its bat: the fast, vectorized path.

Implements Section 4.1 (eqs. 39-42, 44), Section 5.1 (eqs. 52, 54) and the rigid-body
dynamics of the arm of Section 5.2 (the M(θ) of eq. 55-56, with gravity) of Jia, Gardner
and Mu (IJRR 2019). Angles are the paper's: φ1 is the polar angle of link 1 from the
world x axis (x right, y up, in the work plane Π), φ2 the angle of link 2 relative to
link 1, φ_b the bat's rotation relative to link 2. `side` is +1 for the bat's front face
and -1 for its back face: the paper's "∓" and "±" take their upper sign on the front.

The parameters (`PlanarModel`) are derived from the Pinocchio model by `wambat.model.arm`;
every function here is pure NumPy over leading batch axes and is tested against
Pinocchio in tests/model/arm/test_planar.py.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wambat.errors import InputError

__all__ = [
    "PlanarModel",
    "bat_angle",
    "check_side",
    "contact_jacobian",
    "contact_offset",
    "contact_point",
    "contact_velocity",
    "coriolis",
    "forward_dynamics",
    "gravity_torque",
    "inverse_dynamics",
    "link2_end",
    "link_directions",
    "mass_matrix",
    "normal",
    "on_bat",
    "perp",
    "tangent",
]


ON_BAT_SLACK = 1e-12  # [m] round-off allowed at the tip in (44) (l_b is measured from the model)


@dataclass(frozen=True)
class PlanarModel:
    """The planar arm: geometry of Fig. 6 / 7(b) and the two bodies' inertial parameters.

    Body 1 is everything that turns with J1 (WAM links 2 and 3), body 2 everything that
    turns with J2 (WAM link 4 and the bat). A body's COM lies at distance `r` from its
    joint axis, at angle `beta` from its link direction (l̂1 or l̂2); `inertia` is about
    the COM, about the axis normal to Π.
    """

    l1: float        # [m] J1 -> J2
    l2: float        # [m] J2 -> end of link 2 (bat mount)
    phi_b: float     # [rad] bat rotation relative to link 2
    l_b: float       # [m] bat length
    m1: float        # [kg]
    r1: float        # [m]
    beta1: float     # [rad]
    inertia1: float  # [kg m²]
    m2: float        # [kg]
    r2: float        # [m]
    beta2: float     # [rad]
    inertia2: float  # [kg m²]
    gravity: float   # [m/s²] along -y

    def __post_init__(self) -> None:
        for name in ("l1", "l2", "l_b", "m1", "m2", "inertia1", "inertia2"):
            if not float(getattr(self, name)) > 0.0:
                raise InputError(f"PlanarModel.{name} = {getattr(self, name)!r} must be > 0")


def check_side(side: object) -> np.ndarray:
    """Return `side` as an int array; every entry must be +1 (front) or -1 (back)."""
    s = np.asarray(side)
    if (s.dtype.kind not in "iuf" or isinstance(side, (bool, np.bool_)) or s.size == 0
            or not np.all((s == 1) | (s == -1))):   # not True, "1", 1+0j
        raise InputError(f"side = {side!r} must be +1 (front) or -1 (back)")
    return s.astype(int)


def perp(v: np.ndarray) -> np.ndarray:
    """Rotate vectors (..., 2) through +π/2 (the paper's subscript ⊥, Section 1.3)."""
    return np.stack([-v[..., 1], v[..., 0]], axis=-1)


def _unit(angle: np.ndarray) -> np.ndarray:
    return np.stack([np.cos(angle), np.sin(angle)], axis=-1)


def link_directions(phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors l̂1, l̂2 (..., 2) along the links; phi: (..., 2) [rad]. eq. (39)"""
    phi = np.asarray(phi, dtype=float)
    return _unit(phi[..., 0]), _unit(phi[..., 0] + phi[..., 1])  # eq. (39)


def bat_angle(model: PlanarModel, phi: np.ndarray) -> np.ndarray:
    """Polar angle φ1 + φ2 + φ_b (...) of the bat's axis, pointing from its mount to its tip."""
    phi = np.asarray(phi, dtype=float)
    return phi[..., 0] + phi[..., 1] + model.phi_b


def normal(model: PlanarModel, phi: np.ndarray, side: object) -> np.ndarray:
    """Contact normal n̂ (..., 2) pointing into the object. eq. (41)"""
    s = check_side(side)
    psi = bat_angle(model, phi)
    return s[..., None] * np.stack([np.sin(psi), -np.cos(psi)], axis=-1)  # eq. (41)


def tangent(model: PlanarModel, phi: np.ndarray, side: object) -> np.ndarray:
    """Contact tangent t̂ = n̂ turned through -π/2 (..., 2): t̂ = ∓(cos, sin)(φ1+φ2+φ_b)."""
    s = check_side(side)
    return -s[..., None] * _unit(bat_angle(model, phi))  # text after eq. (42)


def link2_end(model: PlanarModel, phi: np.ndarray) -> np.ndarray:
    """End of link 2, l1 l̂1 + l2 l̂2 (..., 2) [m]: where the bat is mounted."""
    l1_hat, l2_hat = link_directions(phi)
    return model.l1 * l1_hat + model.l2 * l2_hat


def contact_point(model: PlanarModel, phi: np.ndarray, a: np.ndarray, side: object,
                  offset: float = 0.0) -> np.ndarray:
    """Point c (..., 2) [m] on the bat at signed offset `a` [m] along t̂. eq. (42)

    `offset` moves the point along n̂ off the bat's centre line (the paper's bat is a
    line; pass the arm's `face_offset` for a point on the physical face).
    """
    a = np.asarray(a, dtype=float)
    c = link2_end(model, phi) + a[..., None] * tangent(model, phi, side)  # eq. (42)
    if offset:
        c = c + offset * normal(model, phi, side)
    return c


def contact_offset(model: PlanarModel, phi: np.ndarray, c: np.ndarray, side: object) -> np.ndarray:
    """Signed offset a = t̂ᵀ(c - l1 l̂1 - l2 l̂2) (...) [m] of a point c (..., 2)."""
    d = np.asarray(c, dtype=float) - link2_end(model, phi)
    return np.sum(tangent(model, phi, side) * d, axis=-1)


def on_bat(model: PlanarModel, a: np.ndarray, side: object) -> np.ndarray:
    """Mask (...): the offset `a` lies on the bat, ∓a ∈ (0, l_b]. eq. (44)"""
    s = check_side(side)
    u = -s * np.asarray(a, dtype=float)  # eq. (44): ∓ t̂ᵀ(c - l1 l̂1 - l2 l̂2)
    return (u > 0.0) & (u <= model.l_b + ON_BAT_SLACK)


def contact_jacobian(model: PlanarModel, phi: np.ndarray, a: np.ndarray, side: object,
                     offset: float = 0.0) -> np.ndarray:
    """J = ∂c/∂φ (..., 2, 2) with a fixed, so that u_b = J ω. Columns: eq. (52)."""
    l1_hat, l2_hat = link_directions(phi)
    a = np.asarray(a, dtype=float)[..., None]
    n_hat = normal(model, phi, side)
    col2 = model.l2 * perp(l2_hat) + a * n_hat  # eq. (52): (l2 l̂2⊥ + a n̂)
    if offset:
        col2 = col2 - offset * tangent(model, phi, side)  # d(offset n̂)/dt = offset (ω1+ω2) n̂⊥
    col1 = model.l1 * perp(l1_hat) + col2
    return np.stack([col1, col2], axis=-1)


def contact_velocity(model: PlanarModel, phi: np.ndarray, omega: np.ndarray, a: np.ndarray,
                     side: object, offset: float = 0.0) -> np.ndarray:
    """Velocity u_b (..., 2) [m/s] of the bat point at offset a; omega (..., 2) [rad/s]. eq. (52)"""
    omega = np.asarray(omega, dtype=float)
    J = contact_jacobian(model, phi, a, side, offset)
    return np.einsum("...ij,...j->...i", J, omega)  # eq. (52)


# ----------------------------------------------------------------------------- dynamics
# Lagrangian of two rigid bodies turning about parallel axes normal to Π, gravity along -y.


def _com_angle2(model: PlanarModel, phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return phi[..., 1] + model.beta2, phi[..., 0] + phi[..., 1] + model.beta2


def mass_matrix(model: PlanarModel, phi: np.ndarray) -> np.ndarray:
    """Joint-space mass matrix M(φ) (..., 2, 2) [kg m²] of the arm with its bat (eq. 55)."""
    phi = np.asarray(phi, dtype=float)
    rel, _ = _com_angle2(model, phi)
    m2, r2, l1 = model.m2, model.r2, model.l1
    i22 = model.inertia2 + m2 * r2**2
    m12 = i22 + m2 * l1 * r2 * np.cos(rel)
    m11 = (model.inertia1 + model.m1 * model.r1**2 + i22 + m2 * l1**2
           + 2.0 * m2 * l1 * r2 * np.cos(rel))
    m22 = np.broadcast_to(i22, m11.shape)
    return np.stack([np.stack([m11, m12], -1), np.stack([m12, m22], -1)], -2)


def coriolis(model: PlanarModel, phi: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """Coriolis and centrifugal torques C(φ, ω) ω (..., 2) [N m]."""
    phi, omega = np.asarray(phi, dtype=float), np.asarray(omega, dtype=float)
    rel, _ = _com_angle2(model, phi)
    h = model.m2 * model.l1 * model.r2 * np.sin(rel)
    w1, w2 = omega[..., 0], omega[..., 1]
    return np.stack([-h * (2.0 * w1 * w2 + w2**2), h * w1**2], axis=-1)


def gravity_torque(model: PlanarModel, phi: np.ndarray) -> np.ndarray:
    """Gravity torques N(φ) (..., 2) [N m]: the torques that hold the arm still."""
    phi = np.asarray(phi, dtype=float)
    _, abs2 = _com_angle2(model, phi)
    g2 = model.gravity * model.m2 * model.r2 * np.cos(abs2)
    g1 = (model.gravity * (model.m1 * model.r1 * np.cos(phi[..., 0] + model.beta1)
                           + model.m2 * model.l1 * np.cos(phi[..., 0])) + g2)
    return np.stack([g1, g2], axis=-1)


def inverse_dynamics(model: PlanarModel, phi: np.ndarray, omega: np.ndarray,
                     alpha: np.ndarray) -> np.ndarray:
    """Joint torques τ = M α + C ω + N (..., 2) [N m]; alpha: (..., 2) [rad/s²]."""
    M = mass_matrix(model, phi)
    return (np.einsum("...ij,...j->...i", M, np.asarray(alpha, dtype=float))
            + coriolis(model, phi, omega) + gravity_torque(model, phi))


def forward_dynamics(model: PlanarModel, phi: np.ndarray, omega: np.ndarray,
                     tau: np.ndarray) -> np.ndarray:
    """Joint accelerations α = M⁻¹(τ - C ω - N) (..., 2) [rad/s²]; tau: (..., 2) [N m]."""
    M = mass_matrix(model, phi)
    rhs = np.asarray(tau, dtype=float) - coriolis(model, phi, omega) - gravity_torque(model, phi)
    det = M[..., 0, 0] * M[..., 1, 1] - M[..., 0, 1] * M[..., 1, 0]
    a1 = (M[..., 1, 1] * rhs[..., 0] - M[..., 0, 1] * rhs[..., 1]) / det
    a2 = (M[..., 0, 0] * rhs[..., 1] - M[..., 1, 0] * rhs[..., 0]) / det
    return np.stack([a1, a2], axis=-1)
