"""The paper's image → Π mapping from a printed grid (Appendix F, Figs. 18-19, footnote 20).

A grid of 0.05265 m squares lies in Π; the image coordinates of its 71 × 27 measured
vertices (columns × rows) are fitted row by row with quadratics v = a2 u² + a1 u + a0
(the lateral curves f_k = a3 v − a2 u² − a1 u − a0, a3 > 0) and column by column with
u = b2 v² + b1 v + b0 (g_k = b3 u − b2 v² − b1 v − b0, b3 > 0); each coefficient vector
is normalized to unit length, and vertices are polished by intersecting their row and
column curves. The grid is extended by 5 rows downwards and 6 columns leftwards: each
coefficient, as a function of the curve's index, is fitted with a cubic and evaluated
at the new indices (not normalized again). So there are 32 rows and 77 columns of curves.

An image point q between rows i, i+1 and columns j, j+1 satisfies
    α f_i(q) + (1 − α) f_{i+1}(q) = 0,   β g_j(q) + (1 − β) g_{j+1}(q) = 0,
and the homotopy curves are taken as the images of the grid lines y = α y_i + (1 − α) y_{i+1}
and x = β x_j + (1 − β) x_{j+1}, so
    p = (β p1x + (1 − β) p2x, α p1y + (1 − α) p4y)
with q1 (upper left), q2 (upper right), q4 (lower left) of the curvilinear cell. The
printed mapping, p = (α p1x + (1 − α) p2x, β p1y + (1 − β) p4y), swaps α and β against the
paragraph before it (which pairs the f-homotopy with a line of constant y); the version
here is the consistent one. The two equations are each linear in one unknown, so the
Newton iteration of footnote 20 (from α, β given by projecting q on q1q2 and q1q4)
converges in one step; `image_to_world(method="newton")` runs it, the default uses the
closed form. Image coordinates are pixels (u right, v down); world metres.

Note on sizes: with 27 row curves and 71 column curves the grid has 27 × 71 vertices and
the extended one 32 × 77 vertices, i.e. 76 × 31 squares (4.001 × 1.632 m); the paper
states 4.0592 × 1.6849 m, which matches 77 × 32 squares. This module follows the curve
counts.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from wambat.errors import InputError
from wambat.perception.camera import PlanePoints
from wambat.validate import finite_array, non_negative

if TYPE_CHECKING:
    from wambat.perception.camera import Camera

__all__ = ["GRID_SPACING", "GridLayout", "GridMap", "fit_grid", "synthetic_vertices"]

GRID_SPACING = 0.05265       # [m] side of the printed squares (Appendix F)
MEASURED_COLS, MEASURED_ROWS = 71, 27
EXTRA_LEFT, EXTRA_DOWN = 6, 5
_POLISH_ITERATIONS = 8


@dataclass(frozen=True)
class GridLayout:
    """Where the extended grid's vertices lie in Π: column x_j, row y_i (rows top to bottom)."""

    x0: float                       # [m] x of the extended grid's left column
    y0: float                       # [m] y of its top row
    spacing: float = GRID_SPACING
    n_cols: int = MEASURED_COLS + EXTRA_LEFT
    n_rows: int = MEASURED_ROWS + EXTRA_DOWN
    extra_left: int = EXTRA_LEFT
    extra_down: int = EXTRA_DOWN

    @classmethod
    def centred(cls, center: tuple[float, float]) -> GridLayout:
        """The extended grid centred on `center` (x, y) [m] (the camera's optical axis)."""
        n_cols, n_rows = MEASURED_COLS + EXTRA_LEFT, MEASURED_ROWS + EXTRA_DOWN
        return cls(x0=center[0] - (n_cols - 1) * GRID_SPACING / 2,
                   y0=center[1] + (n_rows - 1) * GRID_SPACING / 2)

    @property
    def xs(self) -> np.ndarray:
        return self.x0 + self.spacing * np.arange(self.n_cols)

    @property
    def ys(self) -> np.ndarray:
        return self.y0 - self.spacing * np.arange(self.n_rows)

    def vertices(self) -> np.ndarray:
        """World vertices (n_rows, n_cols, 2) [m] of the extended grid."""
        X, Y = np.meshgrid(self.xs, self.ys)
        return np.stack([X, Y], axis=-1)

    def measured(self) -> tuple[slice, slice]:
        """(row, column) slices of the measured subgrid: the upper right 27 × 71."""
        return slice(0, self.n_rows - self.extra_down), slice(self.extra_left, self.n_cols)


def synthetic_vertices(camera: Camera, layout: GridLayout, noise_px: float = 0.1,
                       rng: np.random.Generator | None = None) -> np.ndarray:
    """Measured image vertices (27, 71, 2) [px]: the true vertices projected, plus noise."""
    non_negative("noise_px", noise_px)
    rng = rng if rng is not None else np.random.default_rng(0)
    rs, cs = layout.measured()
    uv = camera.project(layout.vertices()[rs, cs])
    return uv + rng.normal(0.0, noise_px, uv.shape)


def _quadratic_fits(t: np.ndarray, s: np.ndarray, normalize: bool = True) -> np.ndarray:
    """Per curve (leading axis) least-squares s = c2 t² + c1 t + c0 → unit (c3=1, c2, c1, c0)."""
    A = np.stack([t * t, t, np.ones_like(t)], axis=-1)                  # (n, m, 3)
    AtA = np.einsum("nmi,nmj->nij", A, A)
    c = np.linalg.solve(AtA, np.einsum("nmi,nm->ni", A, s)[..., None])[..., 0]
    vec = np.concatenate([np.ones((c.shape[0], 1)), c], axis=1)          # (a3, a2, a1, a0)
    return vec / np.linalg.norm(vec, axis=1, keepdims=True) if normalize else vec


def _extrapolate(coef: np.ndarray, new_index: np.ndarray) -> np.ndarray:
    """Cubic fit p_i(k) over each coefficient of curves k = 1..n, evaluated at `new_index`."""
    k = np.arange(1, coef.shape[0] + 1, dtype=float)
    return np.stack([np.polyval(np.polyfit(k, coef[:, i], 3), new_index)
                     for i in range(coef.shape[1])], axis=-1)


def _eval(coef: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """c3 a − c2 b² − c1 b − c0 for curves coef (..., 4) at points (a, b)."""
    return coef[..., 0] * a - (coef[..., 1] * b + coef[..., 2]) * b - coef[..., 3]


@dataclass(frozen=True)
class GridMap:
    """The fitted mapping: row curves f (n_rows, 4), column curves g (n_cols, 4), vertices."""

    layout: GridLayout
    rows: np.ndarray       # (n_rows, 4) (a3, a2, a1, a0) of f_k, top to bottom
    cols: np.ndarray       # (n_cols, 4) (b3, b2, b1, b0) of g_k, left to right
    vertices: np.ndarray   # (n_rows, n_cols, 2) [px] intersections of the curves (polished)

    def cells(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Row i and column j of the cell holding each point (...), and f, g at the point."""
        f = _eval(self.rows, q[..., None, 1], q[..., None, 0])           # (..., n_rows)
        g = _eval(self.cols, q[..., None, 0], q[..., None, 1])           # (..., n_cols)
        i = np.count_nonzero(f > 0.0, axis=-1) - 1                       # rows above q
        j = np.count_nonzero(g > 0.0, axis=-1) - 1                       # columns left of q
        return i, j, f, g

    def image_to_world(self, pixels: np.ndarray, method: str = "closed") -> PlanePoints:
        """World (x, y) [m] of image points (..., 2) [px]; outside the grid: NaN, not valid.

        method: "closed" (α, β from the linear equations) or "newton" (footnote 20).
        """
        q = finite_array("pixels", pixels, (2,))
        if method not in ("closed", "newton"):
            raise InputError(f"method = {method!r} must be 'closed' or 'newton'")
        i, j, f, g = self.cells(q)
        valid = (i >= 0) & (i < self.layout.n_rows - 1) & (j >= 0) & (j < self.layout.n_cols - 1)
        ic, jc = np.clip(i, 0, self.layout.n_rows - 2), np.clip(j, 0, self.layout.n_cols - 2)
        fi, fi1 = np.take_along_axis(f, ic[..., None], -1)[..., 0], \
            np.take_along_axis(f, ic[..., None] + 1, -1)[..., 0]
        gj, gj1 = np.take_along_axis(g, jc[..., None], -1)[..., 0], \
            np.take_along_axis(g, jc[..., None] + 1, -1)[..., 0]
        if method == "closed":
            alpha = fi1 / (fi1 - fi)
            beta = gj1 / (gj1 - gj)
        else:
            alpha, beta = self._newton(q, ic, jc, fi, fi1, gj, gj1)
        xs, ys = self.layout.xs, self.layout.ys
        x = beta * xs[jc] + (1.0 - beta) * xs[jc + 1]
        y = alpha * ys[ic] + (1.0 - alpha) * ys[ic + 1]
        world = np.stack([x, y], axis=-1)
        return PlanePoints(world=np.where(valid[..., None], world, np.nan), valid=valid)

    def _newton(self, q, i, j, fi, fi1, gj, gj1, tol: float = 1e-12, max_iter: int = 10):
        """Footnote 20: Newton on (α, β), started from projections on q1q2 and q1q4."""
        q1, q2, q4 = self.vertices[i, j], self.vertices[i, j + 1], self.vertices[i + 1, j]
        t_x = np.einsum("...k,...k->...", q - q1, q2 - q1) / np.sum((q2 - q1) ** 2, -1)
        t_y = np.einsum("...k,...k->...", q - q1, q4 - q1) / np.sum((q4 - q1) ** 2, -1)
        beta, alpha = 1.0 - np.clip(t_x, 0, 1), 1.0 - np.clip(t_y, 0, 1)
        for _ in range(max_iter):
            r = np.stack([alpha * fi + (1 - alpha) * fi1, beta * gj + (1 - beta) * gj1], -1)
            da, db = r[..., 0] / (fi - fi1), r[..., 1] / (gj - gj1)     # diagonal Jacobian
            alpha, beta = alpha - da, beta - db
            if np.all(np.abs(da) < tol) and np.all(np.abs(db) < tol):
                break
        return alpha, beta


def _polish(rows: np.ndarray, cols: np.ndarray, start: np.ndarray) -> np.ndarray:
    """Intersections (n_rows, n_cols, 2) of every row curve with every column curve (Newton)."""
    a, b = rows[:, None, :], cols[None, :, :]
    uv = start.copy()
    for _ in range(_POLISH_ITERATIONS):
        u, v = uv[..., 0], uv[..., 1]
        F = np.stack([_eval(a, v, u), _eval(b, u, v)], axis=-1)
        J = np.empty(uv.shape + (2,))
        J[..., 0, 0] = -(2 * a[..., 1] * u + a[..., 2])
        J[..., 0, 1] = a[..., 0]
        J[..., 1, 0] = b[..., 0]
        J[..., 1, 1] = -(2 * b[..., 1] * v + b[..., 2])
        uv = uv - np.linalg.solve(J, F[..., None])[..., 0]
    return uv


def fit_grid(image_vertices: np.ndarray, layout: GridLayout, normalize: bool = True) -> GridMap:
    """Fit the row and column curves to measured vertices (27, 71, 2) [px], extend the grid.

    normalize: scale each coefficient vector to unit length before the cubic
    extrapolation, as the paper does; False keeps a3 = b3 = 1 (then each coefficient is a
    smooth function of the curve index and the extrapolation is far better: see
    docs/perception.md).
    """
    q = finite_array("image_vertices", image_vertices, (None, None, 2))
    rs, cs = layout.measured()
    n_r, n_c = rs.stop - rs.start, cs.stop - cs.start
    if q.shape[:2] != (n_r, n_c):
        raise InputError(f"image_vertices has shape {q.shape}, expected ({n_r}, {n_c}, 2)")
    rows_m = _quadratic_fits(q[..., 0], q[..., 1], normalize)            # v(u) per row
    cols_m = _quadratic_fits(q[..., 1].T, q[..., 0].T, normalize)        # u(v) per column
    down = np.arange(n_r + 1, n_r + layout.extra_down + 1.0)           # indices 28..32
    rows = np.concatenate([rows_m, _extrapolate(rows_m, down)])
    cols = np.concatenate([_extrapolate(cols_m, np.arange(1.0 - layout.extra_left, 1.0)), cols_m])
    # Newton starts: measured vertices; a regular lattice for the extrapolated ones
    pitch = (q[-1, -1] - q[0, 0]) / np.array([n_c - 1, n_r - 1])
    jj, ii = np.meshgrid(np.arange(layout.n_cols) - cs.start, np.arange(layout.n_rows))
    start = q[0, 0] + np.stack([jj * pitch[0], ii * pitch[1]], axis=-1)
    start[rs, cs] = q
    return GridMap(layout=layout, rows=rows, cols=cols, vertices=_polish(rows, cols, start))
