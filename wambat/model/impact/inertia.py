"""Inverse inertia matrices of the contact problem (Section 2.1 and 5.2).

The inverse inertia matrix W maps an impulse I on the object to the change of the
contact velocity v = u_o - u_b, eq. (4): dv = W I. Three forms:

- `inverse_inertia_free`: two free rigid bodies, eq. (5);
- `inverse_inertia_object`: the object against a bat of infinite inertia, eq. (57)
  (the paper's choice for the arm);
- `inverse_inertia_arm`: the object against the bat held by an arm with joint-space
  mass matrix M and contact-point Jacobian J (u_b = J theta_dot), the exact form
  that eq. (56) implies: W = W_o + J M^-1 J^T.

`joint_velocity_jump` gives the arm's joint-velocity change of eq. (56). Every
function is vectorized over leading batch axes; masses in kg, moments of inertia
in kg m^2, lengths in m, impulses in N s.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike

from wambat.errors import InputError

__all__ = [
    "INVERSE_INERTIA",
    "inverse_inertia",
    "inverse_inertia_arm",
    "inverse_inertia_free",
    "inverse_inertia_object",
    "joint_velocity_jump",
    "perp",
]


def perp(r: ArrayLike) -> np.ndarray:
    """r_perp = (-r_y, r_x): r rotated by +pi/2 (Section 2.1). r: (..., 2) -> (..., 2)."""
    r = np.asarray(r, dtype=float)
    return np.stack((-r[..., 1], r[..., 0]), axis=-1)


def _body_term(m: ArrayLike, sigma: ArrayLike, r: ArrayLike) -> np.ndarray:
    """I/m + r_perp r_perp^T / sigma for one rigid body: (..., 2, 2)."""
    m_ = np.asarray(m, dtype=float)[..., None, None]
    sigma_ = np.asarray(sigma, dtype=float)[..., None, None]
    rp = perp(r)
    return np.eye(2) / m_ + rp[..., :, None] * rp[..., None, :] / sigma_


def inverse_inertia_object(m_o: ArrayLike, sigma_o: ArrayLike, r_o: ArrayLike) -> np.ndarray:
    """W of the object against an immovable bat, eq. (57).

    m_o: (...) object mass [kg]; sigma_o: (...) its moment of inertia [kg m^2];
    r_o: (..., 2) contact point relative to the object's centre of mass [m].
    Returns (..., 2, 2) [1/kg].
    """
    return _body_term(m_o, sigma_o, r_o)  # eq. (57)


def inverse_inertia_free(m_o: ArrayLike, sigma_o: ArrayLike, r_o: ArrayLike, m_b: ArrayLike,
                         sigma_b: ArrayLike, r_b: ArrayLike) -> np.ndarray:
    """W of two free rigid bodies (object and bat), eq. (5).

    m_*, sigma_*: (...) masses [kg] and moments of inertia [kg m^2]; r_o, r_b: (..., 2)
    contact point relative to each centre of mass [m]. Returns (..., 2, 2) [1/kg].
    """
    # eq. (5): (m_o + m_b)/(m_o m_b) 1 + r_o_perp r_o_perp^T/sigma_o + r_b_perp r_b_perp^T/sigma_b
    return _body_term(m_o, sigma_o, r_o) + _body_term(m_b, sigma_b, r_b)


def inverse_inertia_arm(m_o: ArrayLike, sigma_o: ArrayLike, r_o: ArrayLike, J: ArrayLike,
                        M: ArrayLike) -> np.ndarray:
    """W of the object against the bat on an arm of finite inertia: W_o + J M^-1 J^T.

    J: (..., 2, k) Jacobian of the bat's contact point, u_b = J theta_dot [m/rad];
    M: (..., k, k) the arm's joint-space mass matrix [kg m^2] (k = 2 for the paper's
    arm; a free bat has k = 3 with generalized coordinates (x, y, angle)).
    From eq. (56), M d(theta_dot) = -J^T I, so d(u_b) = -J M^-1 J^T I and
    dv = d(u_o) - d(u_b) = (W_o + J M^-1 J^T) I. Returns (..., 2, 2) [1/kg].
    """
    J = np.asarray(J, dtype=float)
    M = np.asarray(M, dtype=float)
    MinvJt = np.linalg.solve(M, np.swapaxes(J, -1, -2))  # (..., k, 2)
    return inverse_inertia_object(m_o, sigma_o, r_o) + J @ MinvJt


def joint_velocity_jump(J: ArrayLike, M: ArrayLike, impulse: ArrayLike) -> np.ndarray:
    """The arm's joint-velocity change at impact, eq. (56): d(theta_dot) = -M^-1 J^T I.

    J: (..., 2, k) [m/rad]; M: (..., k, k) [kg m^2]; impulse: (..., 2) on the object
    [N s]. Returns (..., k) [rad/s].
    """
    J = np.asarray(J, dtype=float)
    M = np.asarray(M, dtype=float)
    JtI = np.einsum("...ij,...i->...j", J, np.asarray(impulse, dtype=float))
    return -np.linalg.solve(M, JtI[..., None])[..., 0]  # eq. (56)


INVERSE_INERTIA: dict[str, Callable[..., np.ndarray]] = {
    "object": inverse_inertia_object,
    "free": inverse_inertia_free,
    "arm": inverse_inertia_arm,
}
_KIND_ARGS = {"object": (), "free": ("m_b", "sigma_b", "r_b"), "arm": ("J", "M")}


def inverse_inertia(m_o: ArrayLike, sigma_o: ArrayLike, r_o: ArrayLike, *, kind: str | None = None,
                    **bat) -> np.ndarray:
    """W of the contact problem in one of three forms, chosen by keyword.

    - `inverse_inertia(m_o, sigma_o, r_o)`: immovable bat, eq. (57);
    - `inverse_inertia(m_o, sigma_o, r_o, m_b=..., sigma_b=..., r_b=...)`: free bat, eq. (5);
    - `inverse_inertia(m_o, sigma_o, r_o, J=..., M=...)`: bat on an arm, W_o + J M^-1 J^T.

    `kind` ("object", "free", "arm") may be given to state the form explicitly; it is
    otherwise inferred from the keywords. Shapes as in the three functions.
    """
    if kind is None:
        kind = next((k for k, names in _KIND_ARGS.items() if names and names[0] in bat), "object")
    if kind not in INVERSE_INERTIA:
        raise InputError(f"kind = {kind!r} must be one of {sorted(INVERSE_INERTIA)}")
    names = _KIND_ARGS[kind]
    if set(bat) != set(names):
        raise InputError(
            f"inverse_inertia(kind={kind!r}) takes bat keywords {list(names)}, got {sorted(bat)}"
        )
    return INVERSE_INERTIA[kind](m_o, sigma_o, r_o, *(bat[k] for k in names))
