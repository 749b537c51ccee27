"""The paper's worked impact examples: the five instances of Fig. 3 (Section 2.5).

`random_impacts` draws valid random impact problems for property tests and
benchmarks.

An ellipse (the bat) hits a pentagon (the object) at the origin. The caption gives
the shapes, masses, moments of inertia and velocities; the contact normal is the
ellipse's outward normal at the origin, and r_b, r_o run from the centres of mass
to the origin. `polygon_properties` and `ellipse_properties` recompute area,
centroid and polar moment per unit mass so the caption's numbers can be checked.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from wambat.model.impact.inertia import inverse_inertia_free, inverse_inertia_object
from wambat.model.impact.velocities import contact_velocity

__all__ = [
    "FIG3_LABELS",
    "Fig3Instance",
    "ellipse_normal",
    "ellipse_properties",
    "fig3_instance",
    "polygon_properties",
    "random_impacts",
]

# Fig. 3 caption
ELLIPSE_CENTER = (-0.0682, 0.0)  # [m]
ELLIPSE_ANGLE = 0.1976  # rotation from the canonical ellipse [rad]
ELLIPSE_AXES = (0.07, 0.045)  # semi-axes of x^2/0.07^2 + y^2/0.045^2 = 1 [m]
M_B, SIGMA_B = 0.252, 4.36275e-4  # ellipse mass [kg], moment of inertia [kg m^2]
PENTAGON = ((0.0, 0.0), (0.05, -0.02), (0.07, 0.0), (0.07, 0.05), (0.01, 0.03))  # ccw [m]
M_O, SIGMA_O = 0.180, 1.008918e-4
E = 0.95
V_B, OMEGA_B, OMEGA_O = (2.345, 4.339), 9.011, -30.0
MU = {"b": 0.5, "c": 0.95, "d": 0.3, "e": 0.8, "f": 0.01}
V_O = {"b": (-1.52, -2.75), "c": (-1.52, -2.75), "e": (-1.52, -2.75),
       "d": (0.0, 7.5), "f": (0.0, 7.5)}
FIG3_LABELS = tuple(MU)


def polygon_properties(vertices: ArrayLike) -> tuple[float, np.ndarray, float]:
    """Area, centroid and polar moment of area about the centroid divided by the area.

    vertices: (k, 2) in counter-clockwise order [m]. Returns (A [m^2], c (2,) [m],
    J_c / A [m^2]) so that sigma = m J_c / A for a uniform lamina.
    """
    p = np.asarray(vertices, dtype=float)
    q = np.roll(p, -1, axis=0)
    w = p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1]
    area = 0.5 * w.sum()
    centroid = ((p + q) * w[:, None]).sum(axis=0) / (6.0 * area)
    J_origin = (w * (p[:, 0] ** 2 + p[:, 0] * q[:, 0] + q[:, 0] ** 2
                     + p[:, 1] ** 2 + p[:, 1] * q[:, 1] + q[:, 1] ** 2)).sum() / 12.0
    return float(area), centroid, float(J_origin / area - centroid @ centroid)


def ellipse_properties(axes: tuple[float, float] = ELLIPSE_AXES) -> tuple[float, float]:
    """Area pi a b [m^2] and polar moment per unit mass (a^2 + b^2) / 4 [m^2]."""
    a, b = axes
    return float(np.pi * a * b), (a * a + b * b) / 4.0


def _ellipse_local(point, center=ELLIPSE_CENTER, angle=ELLIPSE_ANGLE) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    d = np.asarray(point, dtype=float) - np.asarray(center)
    return np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])  # R(angle)^T d


def ellipse_level(point: ArrayLike, axes: tuple[float, float] = ELLIPSE_AXES) -> float:
    """x^2/a^2 + y^2/b^2 of `point` in the ellipse frame (1 on the boundary)."""
    x, y = _ellipse_local(point)
    return float((x / axes[0]) ** 2 + (y / axes[1]) ** 2)


def ellipse_normal(point: ArrayLike, axes: tuple[float, float] = ELLIPSE_AXES,
                   angle: float = ELLIPSE_ANGLE) -> np.ndarray:
    """Outward unit normal of the rotated ellipse at `point` (gradient of its level)."""
    x, y = _ellipse_local(point)
    g = np.array([x / axes[0] ** 2, y / axes[1] ** 2])
    c, s = np.cos(angle), np.sin(angle)
    g = np.array([c * g[0] - s * g[1], s * g[0] + c * g[1]])
    return g / np.linalg.norm(g)


@dataclass(frozen=True)
class Fig3Instance:
    """One impact instance of Fig. 3, ready for `solve` (SI units)."""

    label: str
    W: np.ndarray  # (2, 2), eq. (5)
    n: np.ndarray  # (2,) into the pentagon
    v: np.ndarray  # (2,) contact velocity, eq. (2)
    mu: float
    e: float
    r_o: np.ndarray  # (2,) origin minus pentagon centroid
    r_b: np.ndarray  # (2,) origin minus ellipse centre
    v_o: np.ndarray
    omega_o: float
    v_b: np.ndarray
    omega_b: float
    m_o: float = M_O
    sigma_o: float = SIGMA_O
    m_b: float = M_B
    sigma_b: float = SIGMA_B


def fig3_instance(label: str) -> Fig3Instance:
    """The instance (b)..(f) of Fig. 3 built from the caption."""
    if label not in MU:
        raise KeyError(f"Fig. 3 instance {label!r}: expected one of {FIG3_LABELS}")
    contact = np.zeros(2)
    _, centroid, _ = polygon_properties(PENTAGON)
    r_o = contact - centroid
    r_b = contact - np.asarray(ELLIPSE_CENTER)
    v_o, v_b = np.asarray(V_O[label]), np.asarray(V_B)
    v = contact_velocity(v_o, OMEGA_O, r_o, v_b, OMEGA_B, r_b)
    W = inverse_inertia_free(M_O, SIGMA_O, r_o, M_B, SIGMA_B, r_b)
    return Fig3Instance(label=label, W=W, n=ellipse_normal(contact), v=v, mu=MU[label], e=E,
                        r_o=r_o, r_b=r_b, v_o=v_o, omega_o=OMEGA_O, v_b=v_b, omega_b=OMEGA_B)


def random_impacts(rng: np.random.Generator, size: int, mu_max: float = 2.0,
                   zero_tangential: float = 0.05, frictionless: float = 0.05
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """`size` random valid impacts (W, n, v, mu, e) with shapes (N,2,2), (N,2), (N,2), (N,), (N,).

    W: half random SPD matrices (eigenvalues log-uniform over 4 decades, any
    orientation), half eq. (57) of random bodies; contact speeds log-uniform in
    [0.1, 10] m/s at any approach angle; a fraction `zero_tangential` of rows has
    v_t^- = 0 exactly (axis-aligned n), a fraction `frictionless` has mu = 0; a few
    rows have e = 0 or e = 1.
    """
    N = int(size)
    th = rng.uniform(0.0, 2.0 * np.pi, N)
    zero = rng.random(N) < zero_tangential
    th[zero] = 0.5 * np.pi * rng.integers(0, 4, zero.sum())
    n = np.stack((np.cos(th), np.sin(th)), axis=-1)
    n[zero] = np.round(n[zero])  # exact axis directions, so v_t = 0 exactly below
    phi = rng.uniform(0.0, np.pi, N)
    lam = 10.0 ** rng.uniform(-1.0, 3.0, (N, 2))
    c, s = np.cos(phi), np.sin(phi)
    W = np.empty((N, 2, 2))
    W[:, 0, 0] = lam[:, 0] * c * c + lam[:, 1] * s * s
    W[:, 1, 1] = lam[:, 0] * s * s + lam[:, 1] * c * c
    W[:, 0, 1] = W[:, 1, 0] = (lam[:, 0] - lam[:, 1]) * c * s
    body = rng.random(N) < 0.5
    m = 10.0 ** rng.uniform(-3.0, 0.0, N)  # 1 g .. 1 kg
    radius = 10.0 ** rng.uniform(-2.0, -0.5, N)
    sigma = m * radius**2 * rng.uniform(0.1, 1.0, N)
    ang = rng.uniform(0.0, 2.0 * np.pi, N)
    arm = radius * rng.uniform(0.2, 1.5, N)
    r = arm[:, None] * np.stack((np.cos(ang), np.sin(ang)), axis=-1)
    W[body] = inverse_inertia_object(m[body], sigma[body], r[body])
    speed = 10.0 ** rng.uniform(-1.0, 1.0, N)
    approach = rng.uniform(0.02, np.pi - 0.02, N)
    vn, vt = -speed * np.sin(approach), speed * np.cos(approach)
    vt[zero] = 0.0
    t = np.stack((n[:, 1], -n[:, 0]), axis=-1)
    v = vn[:, None] * n + vt[:, None] * t
    mu = rng.uniform(0.0, mu_max, N)
    mu[rng.random(N) < frictionless] = 0.0
    e = rng.uniform(0.0, 1.0, N)
    e[rng.random(N) < 0.03] = 0.0
    e[rng.random(N) < 0.03] = 1.0
    return W, n, v, mu, e
