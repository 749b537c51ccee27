"""The flying objects of Fig. 4(a): moments of inertia from their geometry.

The planar rotation of an object in the work plane Π is about the axis normal to Π
through its centre of mass; `moment_of_inertia` gives σ_o about that axis (the
derivation is in docs/objects.md):

- ball (ping pong ball): a thin spherical shell, σ = (2/3) m r².
- dumbbell: two ping pong balls (thin shells of mass m_b) joined by a thin-walled
  plastic tube of the remaining mass. The tube's rim of radius ρ meets each ball
  where it leaves the sphere, h = √(r² − ρ²) from the ball's centre, so the ball
  centres sit at ±d with d = L/2 + h for the visible tube length L. Then
  σ = 2 (2/3 m_b r² + m_b d²) + m_t (ρ²/2 + L²/12).
- square: a uniform plate with its square face (edge a) in Π, σ = m a²/6.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

__all__ = ["dumbbell_ball_offset", "moment_of_inertia"]


def dumbbell_ball_offset(geometry: Mapping[str, float]) -> float:
    """Distance d from the dumbbell's centre to each ball's centre [m]."""
    r = geometry["ball_diameter"] / 2
    rho = geometry["rod_diameter"] / 2
    if rho >= r:
        raise ValueError(f"rod_diameter = {2 * rho!r} must be smaller than "
                         f"ball_diameter = {2 * r!r}")
    return geometry["rod_length"] / 2 + math.sqrt(r * r - rho * rho)


def moment_of_inertia(shape: str, geometry: Mapping[str, float], mass: float) -> float:
    """σ_o about the axis normal to the work plane through the centre of mass [kg m²]."""
    if shape == "ball":
        r = geometry["diameter"] / 2
        return 2.0 / 3.0 * mass * r * r
    if shape == "dumbbell":
        r = geometry["ball_diameter"] / 2
        m_b = geometry["ball_mass"]
        m_t = mass - 2 * m_b
        if m_t <= 0:
            raise ValueError(f"mass = {mass!r} must exceed twice ball_mass = {2 * m_b!r}")
        d = dumbbell_ball_offset(geometry)
        rho, length = geometry["rod_diameter"] / 2, geometry["rod_length"]
        return 2 * (2.0 / 3.0 * m_b * r * r + m_b * d * d) + m_t * (rho * rho / 2 + length**2 / 12)
    if shape == "square":
        a = geometry["edge"]
        return mass * a * a / 6
    raise ValueError(f"shape = {shape!r} must be one of 'ball', 'dumbbell', 'square'")
