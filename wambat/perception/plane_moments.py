"""What a detected silhouette measures on the plane of motion Π (used by `vision.detect`).

The centroid of an object's silhouette is not the image of its centre: for a sphere the
perspective outline is shifted (`ball_silhouette_offset`); for a planar shape the lens's
curvature biases the image centroid, which `plane_centroid` and `plane_covariance` carry to
the plane to second and third order in the shape's extent from the derivatives of the
image → plane map (`_plane_derivatives`, 3 × 3 stencils of the camera's undistortion).
Section 8 of Jia, Gardner, Mu (IJRR 2019) for the measurement; the expansions are this
project's.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from wambat.perception.camera import Camera

__all__ = ["ball_silhouette_offset", "plane_centroid", "plane_covariance"]

_STENCIL = np.stack(np.meshgrid([-1.0, 0.0, 1.0], [-1.0, 0.0, 1.0], indexing="ij"), axis=-1)


def ball_silhouette_offset(camera, radius: float, world: np.ndarray, n: int = 32) -> np.ndarray:
    """Silhouette centroid minus the centre's image (..., 2) [px] of spheres centred at `world`.

    The outline is the projection of the circle where the cone of rays from the camera
    centre touches the sphere; its polygon centroid (shoelace) is compared with the
    projection of the centre. world: (..., 2) on Π [m]. n = 32 outline points are within
    1e-4 px of n = 256.
    """
    w = np.asarray(world, float)
    S = np.concatenate([w, np.zeros(w.shape[:-1] + (1,))], axis=-1)   # (..., 3)
    a = camera.origin - S
    D = np.sqrt(np.sum(a * a, axis=-1, keepdims=True))
    axis = a / D
    e1 = np.stack([-axis[..., 2], np.zeros(axis.shape[:-1]), axis[..., 0]], -1)  # axis × y
    e1 /= np.sqrt(np.sum(e1 * e1, axis=-1, keepdims=True))
    e2 = np.stack([axis[..., 1] * e1[..., 2] - axis[..., 2] * e1[..., 1],
                   axis[..., 2] * e1[..., 0] - axis[..., 0] * e1[..., 2],
                   axis[..., 0] * e1[..., 1] - axis[..., 1] * e1[..., 0]], -1)   # axis × e1
    c_t = S + axis * (radius * radius / D)                              # tangent circle centre
    r_t = radius * np.sqrt(1.0 - (radius / D) ** 2)
    phi = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    ring = (c_t[..., None, :] + r_t[..., None] * (np.cos(phi)[:, None] * e1[..., None, :]
                                                  + np.sin(phi)[:, None] * e2[..., None, :]))
    uv = camera.project(np.concatenate([ring, S[..., None, :]], axis=-2))  # (..., n + 1, 2)
    x, y = uv[..., :n, 0], uv[..., :n, 1]
    xs, ys = np.roll(x, -1, axis=-1), np.roll(y, -1, axis=-1)
    cross = x * ys - xs * y
    area = cross.sum(axis=-1) / 2
    cx = ((x + xs) * cross).sum(axis=-1) / (6 * area)
    cy = ((y + ys) * cross).sum(axis=-1) / (6 * area)
    return np.stack([cx, cy], axis=-1) - uv[..., n, :]


@dataclass(frozen=True)
class _PlaneDerivatives:
    """The image → plane-z map near image points (n of them): value, Jacobian, Hessian, ∇a/a."""

    X: np.ndarray   # (n, 2) [m]
    J: np.ndarray   # (n, 2, 2) [m/px], J[:, l, j] = ∂X_l/∂u_j
    H: np.ndarray   # (n, 2, 2, 2) [m/px²], H[:, l, j, k] = ∂²X_l/∂u_j∂u_k
    g: np.ndarray   # (n, 2) [1/px], ∂_k det J / det J


def _plane_derivatives(camera, mu: np.ndarray, z: np.ndarray | float = 0.0,
                       step: float = 4.0) -> _PlaneDerivatives:
    """Derivatives of the image → plane-z map at points mu (n, 2) [px] from 3 × 3 stencils.

    One call of the camera's undistortion for all stencils. The map to z = h is the map to
    z = 0 scaled about the camera's foot point by 1 − h/o_z (rays meet parallel planes at
    proportional distances), so every plane shares the same undistorted rays.
    """
    mu = np.atleast_2d(np.asarray(mu, float))
    pts = _STENCIL[None] * step + mu[:, None, None, :]                         # (n, 3, 3, 2)
    X = camera._to_plane_raw(pts.reshape(-1, 2), 0.0).reshape(pts.shape)
    k = 1.0 - np.broadcast_to(np.asarray(z, float), mu.shape[:1]) / camera.origin[2]
    X = camera.origin[:2] + k[:, None, None, None] * (X - camera.origin[:2])
    J = np.stack([(X[:, 2, 1] - X[:, 0, 1]), (X[:, 1, 2] - X[:, 1, 0])], axis=-1) / (2 * step)
    h_uu = (X[:, 2, 1] - 2 * X[:, 1, 1] + X[:, 0, 1]) / step**2
    h_vv = (X[:, 1, 2] - 2 * X[:, 1, 1] + X[:, 1, 0]) / step**2
    h_uv = (X[:, 2, 2] - X[:, 2, 0] - X[:, 0, 2] + X[:, 0, 0]) / (4 * step**2)
    H = np.stack([np.stack([h_uu, h_uv], -1), np.stack([h_uv, h_vv], -1)], -1)  # [n, l, j, k]
    Ji = np.linalg.inv(J)
    g = np.einsum("nlj,njlk->nk", Ji, H.transpose(0, 2, 1, 3))                  # tr(J⁻¹ ∂_k J)
    return _PlaneDerivatives(X=X[:, 1, 1], J=J, H=H, g=g)


def plane_centroid(camera: Camera, mu: np.ndarray, cov: np.ndarray, z: float = 0.0,
                   step: float = 4.0, deriv: _PlaneDerivatives | None = None) -> np.ndarray:
    """Centroid (2,) [m] on the plane z of a planar shape (image centroid mu [px], covariance cov).

    cov: (2, 2) [px²].

    With X(u) the image → plane map, J its Jacobian, H its Hessian and a = |det J| the
    area element, the area centroid on the plane is, to second order in the extent,
        p̄ = X(μ) + J Σ ∇a/a + ½ Σ_jk H_jk Σ_jk,
    which removes the bias of the lens's curvature (0.4 px for the dumbbell at the field's
    edge, where X(μ) alone is off).
    """
    d = deriv if deriv is not None else _plane_derivatives(camera, mu, z, step)
    X0, J, H, g = d.X[0], d.J[0], d.H[0], d.g[0]
    return X0 + J @ (cov @ g) + 0.5 * np.einsum("ljk,jk->l", H, cov)


def plane_covariance(camera: Camera, mu: np.ndarray, cov: np.ndarray, m3: np.ndarray,
                     z: float = 0.0, step: float = 4.0,
                     deriv: _PlaneDerivatives | None = None) -> np.ndarray:
    """Covariance (2, 2) [m²] on the plane z of a shape of image moments mu, cov, m3 [px, px², px³].

    To third order: Σ_w = J Σ Jᵀ + ½ (A + Aᵀ) + J (Σ_k ∇a_k/a M3[:, :, k]) Jᵀ with
    A = J T, T_il = Σ_jk H_ljk M3_ijk. The third-moment terms matter for the square's
    "T", which is not centrally symmetric.
    """
    d = deriv if deriv is not None else _plane_derivatives(camera, mu, z, step)
    J, H, g = d.J[0], d.H[0], d.g[0]
    A = J @ np.einsum("ljk,ijk->il", H, m3)
    return J @ cov @ J.T + 0.5 * (A + A.T) + J @ np.einsum("k,ijk->ij", g, m3) @ J.T
