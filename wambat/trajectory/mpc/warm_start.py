"""A primal-dual warm start for the swing QP when the terminal state moves between cycles.

Since the exact warm start of `_mpc_active` this is the fallback: for the cycles whose
optimum needs a θ or θ̇ box or a torque row, or whose terminal rows are ranges.

ADMM's slow part after a change of (φ_k, ω_k) is the duals (iteration counts from either half
of the new optimum: docs/trajectory-dynamics.md). So the change of both is predicted, per joint,
by the equality-constrained step with the previous active jerk bounds held (the torque rows
and the small θ̈ effort term are left out of the step):

    min Σ_i ½ p_u δu_i²  s.t.  Σ_i g_i δu_i = r (terminal θ, θ̇),  δu_i = 0 where |u_i| is at
    its bound,  g_i = A^{M−1−i} B  (the effect of interval i's jerk on the state at knot M),

    δu_i = −g_iᵀ δν / p_u,  δν = −(Σ_free g_i g_iᵀ / p_u)⁻¹ r  (on θ, θ̇; δν_θ̈ = 0),

whose multipliers are the costates: for the dynamics row of interval i (x_{i+1} − A x_i −
B u_i = 0) δλ_i = −(Aᵀ)^{M−1−i} δν; the terminal rows take δν, the pinned state at knot s
Aᵀ δλ_s, an active jerk row Bᵀ δλ_i (stationarity P x + Aᵀ y = 0 row by row).

`moved_start` applies the step to a `SwingQP` (primal from the previous plan's θ̈, duals
from its last solution) and `warm_vectors` assembles OSQP's (z, y); there the pinned
variables' equality duals are set so that stationarity holds exactly on them (compiled:
`_mpc_jit.warm_vectors`).
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
import scipy.sparse as sp

from wambat.trajectory.mpc import kernels as _mpc_jit

__all__ = ["ACTIVE_DUAL", "QPLayout", "moved_start", "terminal_step", "warm_vectors"]


class QPLayout(Protocol):
    """What the warm start reads of a `wambat.trajectory.mpc.qp.SwingQP`: its layout
    (indices of the variables and rows), scaling, cost and last duals (so that this module
    need not import qp, which imports it)."""

    k: int                    # joints
    m: int                    # intervals
    spacing: float            # Δ [s]
    n_con: int                # rows
    rows_box: slice           # the box rows
    _box: dict[str, np.ndarray]   # "lo", "hi": (K, 4) physical bounds of θ, θ̇, θ̈, jerk
    _x_idx: np.ndarray        # (K, (M+1)·3) state variables of each joint
    _u_idx: np.ndarray        # (K, M) jerk variables
    _dyn_idx: np.ndarray      # (K, 3M) dynamics rows
    _var_scale: np.ndarray    # (n_var,) variable scaling
    _row_scale: np.ndarray    # (n_con,) row scaling
    _p_u: np.ndarray          # (K,) the cost's curvature in the jerk
    _p_a: np.ndarray          # (K,) the cost's curvature in θ̈
    _p_diag: np.ndarray       # (n_var,) the cost's (diagonal) P
    _a_t: sp.csr_matrix       # Aᵀ (n_var, n_con)
    _box_coef: np.ndarray     # (n_var,) the box rows' coefficients
    _y_solved: np.ndarray     # (n_con,) the last solution's duals

# A jerk row whose dual (OSQP's units) exceeds this is held at its bound by the warm-start
# step (`terminal_step`), as is one within 1e-3 of its range from the bound.
ACTIVE_DUAL = 1e-6


def terminal_step(alpha: np.ndarray, x_s: np.ndarray, h: float, target: np.ndarray,
                  p_u: np.ndarray, active: np.ndarray, p_a: np.ndarray | None = None,
                  sweeps: int = 3
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The predicted change of the swing and of its multipliers for a terminal change.

    alpha: (K, n + 1) θ̈ at the knots s..M of the guess; x_s: (K, 3) the pinned state at
    knot s; h: Δ [s]; target: (K, 2) the terminal (φ_k, ω_k) at knot M; p_u: (K,) the
    cost's curvature in the jerk (½ p_u u² per interval); active: (K, n) intervals whose
    jerk sits at a bound (held); p_a: (K,) the curvature in θ̈ (½ p_a θ̈² per knot; None:
    0), taken into account by `sweeps` fixed-point passes. Returns (states (K, n + 1, 3)
    after the step, exact for the constant-jerk dynamics from x_s; jerks (K, n); costates
    (K, n, 3) δλ of the dynamics rows; terminal (K, 2) δν; pinned (K, 3) the change of the
    pinned row's dual).
    """
    k_joints, n1 = alpha.shape
    n = n1 - 1
    p_a = np.zeros(k_joints) if p_a is None else np.asarray(p_a, dtype=float)
    b = np.array([h**3 / 6, h**2 / 2, h])
    d = np.arange(n)[::-1] * h                     # (M − 1 − i) Δ for i = s..M−1
    # g_i = A^{M−1−i} B in closed form (A^k: 1 on the diagonal, kΔ above it, (kΔ)²/2 corner)
    g = np.stack([b[0] + d * b[1] + d**2 / 2 * b[2], b[1] + d * b[2],
                  np.full(n, b[2])], axis=-1)                         # (n, 3)
    jerks0 = np.diff(alpha, axis=1) / h                      # (K, n)
    # the guess integrated exactly from the pinned state
    resid = target - _integrate(x_s, alpha, h)[:, -1, :2]    # (K, 2)
    free = ~active
    # Σ_free g gᵀ / p_u on (θ, θ̇) for every joint at once, and its inverse (2 × 2, closed
    # form); a joint whose terminal rows are (nearly) all held gets no step (cond ≥ 1e12)
    outer = np.stack([g[:, 0] * g[:, 0], g[:, 0] * g[:, 1], g[:, 1] * g[:, 1]], axis=-1)
    g00, g01, g11 = ((free @ outer) / p_u[:, None]).T                   # (K,) each
    det = g00 * g11 - g01 * g01
    half_tr, root = (g00 + g11) / 2, np.sqrt(((g00 - g11) / 2) ** 2 + g01**2)
    with np.errstate(divide="ignore", invalid="ignore"):
        ok = (half_tr - root > 0) & ((half_tr + root) / (half_tr - root) < 1e12)
        inv = np.stack([g11, -g01, -g01, g00], axis=-1).reshape(-1, 2, 2) / det[:, None, None]
    inv[~ok] = 0.0
    nu = np.zeros((k_joints, 3))
    suffix = np.zeros((k_joints, n))     # Σ_{j > i} δθ̈_j: the θ̈ effort's share of δλ_i[2]
    for _ in range(max(1, sweeps) if np.any(p_a > 0) else 1):
        extra = -h * p_a[:, None] * suffix / p_u[:, None] * free           # (K, n)
        rhs = resid - extra @ g[:, :2]                                     # (K, 2)
        nu[:, :2] = -np.einsum("kab,kb->ka", inv, rhs)
        du = -(g @ nu.T).T / p_u[:, None] * free + extra
        d_alpha = np.cumsum(du * h, axis=1)                                # δθ̈ at s+1..M
        suffix = np.cumsum(d_alpha[:, ::-1], axis=1)[:, ::-1]
    jerks = jerks0 + du
    alpha = np.concatenate([alpha[:, :1], alpha[:, :1] + np.cumsum(jerks * h, axis=1)], axis=1)
    states = _integrate(x_s, alpha, h)
    # −(Aᵀ)^k δν (δν_θ̈ = 0), (K, n, 3)
    lam = -np.stack([np.broadcast_to(nu[:, :1], (k_joints, n)),
                     d * nu[:, :1] + nu[:, 1:2],
                     d**2 / 2 * nu[:, :1] + d * nu[:, 1:2]], axis=-1)
    lam[..., 2] -= p_a[:, None] * suffix
    a1 = np.array([[1.0, h, h**2 / 2], [0.0, 1.0, h], [0.0, 0.0, 1.0]])
    pinned = lam[:, 0] @ a1                                  # Aᵀ δλ_s
    return states, jerks, lam, nu[:, :2], pinned


def _integrate(x_s: np.ndarray, alpha: np.ndarray, h: float) -> np.ndarray:
    """(K, n + 1, 3) states from x_s (K, 3) and θ̈ at the knots (K, n + 1), exactly."""
    a0, a1 = alpha[:, :-1], alpha[:, 1:]
    omega = x_s[:, 1:2] + np.concatenate([np.zeros((len(a0), 1)),
                                          np.cumsum(h * (a0 + a1) / 2, axis=1)], axis=1)
    d_theta = h * omega[:, :-1] + h**2 * (a0 / 3 + a1 / 6)
    theta = x_s[:, :1] + np.concatenate([np.zeros((len(a0), 1)),
                                         np.cumsum(d_theta, axis=1)], axis=1)
    return np.stack([theta, omega, alpha], axis=-1)


def moved_start(qp: QPLayout, guess: np.ndarray, s: int, pinned: np.ndarray, jerk0: np.ndarray,
                target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(x, y) for OSQP of the `_mpc_qp.SwingQP` qp: the guess (K, M+1, 3) with its
    pinned knots, moved onto the terminal target (K, 2), and the last solution's duals
    changed to match (`terminal_step`, then `warm_vectors`; compiled: one pass,
    `_mpc_jit.moved_start`)."""
    h = qp.spacing
    if _mpc_jit.available():
        a_t = qp._a_t
        return _mpc_jit.moved_start(
            guess, s, pinned, jerk0, target, qp._box["lo"][:, 3], qp._box["hi"][:, 3],
            ACTIVE_DUAL, qp._p_u, qp._p_a, h, qp._y_solved, qp._row_scale, qp._var_scale,
            qp._p_diag, a_t.indptr, a_t.indices, a_t.data, qp._box_coef, qp.rows_box.start)
    alpha = guess[:, s:, 2].copy()
    alpha[:, 0] = pinned[:, s, 2]
    jerks = np.diff(alpha, axis=1) / h
    lo, hi = qp._box["lo"][:, 3:], qp._box["hi"][:, 3:]
    band = 1e-3 * (hi - lo)
    rows = qp.rows_box.start + qp._u_idx[:, s:]
    active = ((jerks >= hi - band) | (jerks <= lo + band)
              | (np.abs(qp._y_solved[rows]) > ACTIVE_DUAL))
    states, jerks, lam, nu, dpin = terminal_step(alpha, pinned[:, s], h, target, qp._p_u,
                                                 active, qp._p_a, 3)
    return warm_vectors(qp, s, pinned, jerk0, states, jerks, lam, nu, dpin, active)

def warm_vectors(qp: QPLayout, s: int, pinned: np.ndarray, jerk0: np.ndarray, states: np.ndarray,
                 jerks: np.ndarray, lam: np.ndarray, nu: np.ndarray, dpin: np.ndarray,
                 active: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(z, y) for OSQP of qp from the step of `terminal_step` (the NumPy reference
    of `_mpc_jit.warm_vectors`): the pinned knots and jerks, the stepped swing after
    knot s, the last duals plus the step's multipliers, and the pinned rows' duals set
    so that stationarity P z + Aᵀ y = 0 holds exactly on the pinned variables."""
    m, h = qp.m, qp.spacing
    full = np.empty((qp.k, m + 1, 3))
    full[:, : s + 1] = pinned
    full[:, s:] = states
    jerk_full = np.empty((qp.k, m))
    jerk_full[:, :s] = jerk0[:, None]
    jerk_full[:, s:] = jerks
    z = np.concatenate([full.reshape(-1), jerk_full.reshape(-1)]) / qp._var_scale
    dy = np.zeros(qp.n_con)                     # physical multipliers ȳ = R y
    dy[qp._dyn_idx[:, s * 3:]] = lam.reshape(qp.k, -1)
    box = qp.rows_box.start
    dy[box + qp._x_idx[:, s * 3: s * 3 + 3]] = dpin
    dy[box + qp._x_idx[:, m * 3: m * 3 + 2]] = nu
    b = np.array([h**3 / 6, h**2 / 2, h])
    dy[box + qp._u_idx[:, s:]] = np.where(active, lam @ b, 0.0)
    y = qp._y_solved + dy / qp._row_scale
    # the pinned variables' rows are equalities, their duals free
    pinned_vars = np.concatenate([qp._x_idx[:, : (s + 1) * 3].reshape(-1),
                                  qp._u_idx[:, :s].reshape(-1)])
    r = (qp._p_diag * z + qp._a_t @ y)[pinned_vars]
    y[box + pinned_vars] -= r / qp._box_coef[pinned_vars]
    return z, y
