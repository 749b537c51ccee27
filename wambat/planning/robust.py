"""Region mode's robust choice: the found state whose crossing moves least under what the
planner does not know (beyond the paper; issue 13's region mode, measured in issue 14).

Every found cell of Ξ solves the task constraint (53): its nominal crossing of x = d_x is at
d. The cells differ in how far that crossing moves when what the planner assumed is off —
the coefficients (e, μ of the impact, e_d, e_m of the flight (35): Table 2's values, which the
world need not share) and the estimate (the object's velocity and spin at t*). To first order
the crossing's height moves by δq_y = g · δθ, g = ∂q_y/∂θ from `robust_numba.sensitivities`
(θ = e, μ, e_d, e_m, v_o,x, v_o,y, ω_o), and its spread is

    σ² = gᵀ Σ g,   Σ = diag((b_e e)², (b_μ μ)², (b_d e_d)², (b_m e_m)²) ⊕ C_v ⊕ σ_ω²

with b_* the planner's stated relative belief about each coefficient (settings `belief_e`,
`belief_mu`, `belief_e_d`, `belief_e_m`), C_v (2, 2) [m²/s²] the estimate's velocity
covariance and σ_ω its spin's standard deviation (`PredictedObject.uncertainty`; 0 when the
estimate gives none). What the target reads of the move (`robust_window`): a vertical target
(the board, the pins) the height δq_y itself; a horizontal one (the net's opening, passed
downwards) where the flight meets y = d_y, δx = δq_y v_x / (−v_y) with v the velocity at the
crossing (an ascending crossing cannot pass the net downwards: ranked last). With every
cell's nominal miss 0, the probability of landing inside a window of half-extent h,
erf(h / (σ √2)), falls with σ whatever h is, so the smallest σ is the most probable hit.

The margin against Ξ's own motion between cycles (the innermost rule, `search.choose_innermost`)
is kept as a filter: only cells whose scaled boundary distance is at least `robust_margin` ×
the largest are candidates, at most `robust_candidates` of them taken at evenly spaced ranks
of that distance (the innermost first), ranked by σ (ties and states without a finite σ after,
by distance). Without the compiled kernels or under a post-impact predictor other than "rk4"
the ranking is the innermost one (`choose_robust` returns None and the search falls back).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wambat.planning.kernels import kernel

__all__ = ["Spread", "choose_robust", "estimate_uncertainty", "spreads", "uncertainty_matrix"]


@dataclass(frozen=True)
class Spread:
    """The first-order spread of K states' miss at the target."""

    sigma: np.ndarray      # (K,) [m] σ of the miss read by the target (inf: not finite)
    gradient: np.ndarray   # (K, 7) ∂q_y/∂θ, θ as `robust_numba.PARAMETERS`
    q_y: np.ndarray        # (K,) [m] the nominal crossing's height
    v_end: np.ndarray      # (K, 2) [m/s] the velocity at the crossing


def uncertainty_matrix(space) -> np.ndarray:
    """Σ (7, 7) of θ (module docstring) for the space's object, settings and estimate."""
    s, o = space.settings, space.obj
    cov = np.zeros((7, 7))
    rel = (s.belief_e * o.restitution, s.belief_mu * o.friction, s.belief_e_d * o.e_d,
           s.belief_e_m * o.e_m)
    cov[:4, :4] = np.diag(np.square(rel))
    u = getattr(space.predicted, "uncertainty", None)
    if u is not None:
        u = np.asarray(u, dtype=float)
        cov[4:, 4:] = np.where(np.isfinite(u), u, 0.0)
    return cov


def spreads(space, pose: np.ndarray, omega1: np.ndarray, omega2: np.ndarray) -> Spread | None:
    """`Spread` of the states pose (K,), ω1, ω2 (K,) [rad/s] of `space` (None when the
    compiled kernels or the "rk4" post-impact predictor are not there)."""
    impl = kernel("robust_numba")
    exact = space._exact_arguments()
    if impl is None or exact is None:
        return None
    P, W, obj, mu, e, p, e_d, e_m, g, d, t_max = exact
    q_y, v_end, grad = impl.sensitivities(P, W, pose, omega1, omega2, obj, mu, e, p, e_d, e_m,
                                          g, d, t_max, space.settings.task_grid)
    read = np.ones(q_y.shape)
    if space.settings.robust_window == "horizontal":
        with np.errstate(divide="ignore", invalid="ignore"):
            read = np.where(v_end[:, 1] < 0.0, v_end[:, 0] / -v_end[:, 1], np.inf)
    cov = uncertainty_matrix(space)
    with np.errstate(invalid="ignore", over="ignore"):
        var = np.einsum("ki,ij,kj->k", grad, cov, grad)
        sigma = np.sqrt(np.maximum(var, 0.0)) * np.abs(read)
    sigma = np.where(np.isfinite(sigma), sigma, np.inf)
    return Spread(sigma=sigma, gradient=grad, q_y=q_y, v_end=v_end)


def choose_robust(space, poses: np.ndarray, omega2: np.ndarray, found: np.ndarray,
                  omega1: np.ndarray, distance: np.ndarray,
                  limit: int | None = None) -> list[tuple[int, int]] | None:
    """The found cells (row, column) of one segment ranked for region mode's robust choice
    (module docstring): poses (r,) pose indices of the rows, omega2 (q,) [rad/s], found (r, q),
    omega1 (r, q) [rad/s] the cells' ω1 (a table's estimate serves: the sensitivities vary
    slowly), distance (r, q) the scaled boundary distance of `search.boundary_margins`.
    None when the spreads cannot be computed (`spreads`): the caller ranks innermost."""
    s = space.settings
    rows, cols = np.nonzero(found)
    if not rows.size:
        return []
    dist = distance[rows, cols]
    by_distance = np.argsort(-dist, kind="stable")
    keep = by_distance[dist[by_distance] >= s.robust_margin * dist[by_distance[0]]]
    if keep.size > s.robust_candidates:
        ranks = np.unique(np.round(np.linspace(0, keep.size - 1, s.robust_candidates)))
        keep = keep[ranks.astype(int)]
    r, c = rows[keep], cols[keep]
    spread = spreads(space, poses[r], omega1[r, c], omega2[c])
    if spread is None:
        return None
    order = np.argsort(spread.sigma, kind="stable")   # ties: the distance order
    ranked = [(int(r[i]), int(c[i])) for i in order]
    chosen = set(ranked)
    rest = [(int(rows[i]), int(cols[i])) for i in by_distance
            if (int(rows[i]), int(cols[i])) not in chosen]
    return (ranked + rest)[:limit]


def estimate_uncertainty(state, dt: float, rate: float = 0.0) -> np.ndarray | None:
    """The covariance (3, 3) of (v_x, v_y, ω_o) at t* = state.t + dt [s] from the estimate:
    its velocity block (the covariance's (2:4, 2:4), (4, 4) of (p, v)) carried unchanged (the
    drag-free flight's v(t*) = v(t0) − g dt to first order, drag's part left out) and its spin
    σ decayed as the spin, σ_ω e^{−rate·dt}; None when the estimate has no usable covariance
    (missing, not a real finite (4, 4) array), the spin's term 0 when σ_ω is not a finite
    real. Never raises: it runs inside the real-time cycle on whatever the estimate holds."""
    cov = getattr(state, "covariance", None)
    if cov is None:
        return None
    try:
        cov = np.asarray(cov)
        if np.iscomplexobj(cov) or cov.shape != (4, 4):
            return None
        cov = cov.astype(float)
    except (TypeError, ValueError):
        return None
    if not np.all(np.isfinite(cov[2:, 2:])):
        return None
    out = np.zeros((3, 3))
    out[:2, :2] = cov[2:, 2:]
    try:
        sigma = float(getattr(state, "omega_sigma", np.nan))
    except (TypeError, ValueError):
        sigma = math.nan
    if np.isfinite(sigma):
        out[2, 2] = (sigma * np.exp(-rate * dt)) ** 2
    return out
