"""Fitting the drag and Magnus coefficients e_d, e_m of eq. (35) from measured flights (Appendix G).

Two fits:

- `fit_coefficients`: the paper's linear least squares (105). With the initial velocity v⁽⁰⁾ and
  angular velocity ω⁽⁰⁾ known, the closed form (85) is affine in (e_d, e_m):
  p(t) = p̃(t) + M(t) (e_d, e_m)ᵀ (eq. 104), p̃ the gravity-only trajectory (32) from p⁽⁰⁾ = p̄₀.
  Stacking M(t_i) and Δp_i = p̄_i - p̃(t_i) over the samples of one or several throws gives (105).
  M(t) is obtained from `wambat.model.flight.closed_form` itself (columns = its response to
  e_d = 1 and to e_m = 1), so the fit and the predictor cannot disagree. With ω unknown, pass
  ω = 1: the "e_m" fitted is then the product e_m·ω.
- `fit_flights`: nonlinear least squares (scipy.optimize.least_squares) of the initial state of
  every flight together with shared coefficients (e_d, k = e_m·ω) on the accurate model (35),
  integrated by the RK4 predictor with short steps. Real data has no known initial state.

Both report the covariance of the estimate under independent measurement noise of variance R
per coordinate (the paper's R = 1.11e-5 m², Appendix D), from the Jacobian of the residuals.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares
from scipy.sparse import lil_matrix

from wambat.errors import InputError
from wambat.model.flight._inputs import broadcast_inputs
from wambat.model.flight.closed_form import closed_form_eval, gravity_only_eval
from wambat.model.flight.dynamics import GRAVITY
from wambat.model.flight.rk4 import integrate
from wambat.validate import finite, finite_array, non_negative, positive

__all__ = [
    "FIT_MODELS",
    "PAPER_NOISE_VARIANCE",
    "CoefficientFit",
    "FlightFit",
    "Throw",
    "closed_form_basis",
    "fit_coefficients",
    "fit_flights",
]

PAPER_NOISE_VARIANCE = 1.11e-5  # R per position coordinate [m²], Appendix D
FIT_MAX_STEP = 0.01  # RK4 step of the model in `fit_flights` [s]: < 1e-7 m from the reference


@dataclass(frozen=True)
class Throw:
    """One measured flight segment.

    t: (n,) sample times [s] (the first is the start, t₀); positions: (n, 2) measured p̄_i [m];
    v0: (2,) velocity at t₀ [m/s] and omega: angular velocity at t₀ [rad/s] (both needed by (105)
    only); p0: (2,) start position, or None for the paper's choice p⁽⁰⁾ = p̄₀.
    """

    t: np.ndarray
    positions: np.ndarray
    v0: np.ndarray | None = None
    omega: float = 0.0
    p0: np.ndarray | None = None

    def __post_init__(self):
        t = finite_array("t", self.t)
        pos = finite_array("positions", self.positions, shape=(None, 2))
        if t.ndim != 1 or pos.shape[0] != t.shape[0] or t.shape[0] < 2:
            raise InputError(f"t has shape {t.shape} and positions {pos.shape}: expected (n,) "
                             f"and (n, 2) with n >= 2")
        if np.any(np.diff(t) <= 0.0):
            raise InputError(f"t = {t} must be strictly increasing")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "positions", pos)
        if self.v0 is not None:
            object.__setattr__(self, "v0", finite_array("v0", self.v0, shape=(2,)).reshape(2))
        object.__setattr__(self, "omega", finite("omega", self.omega))
        if self.p0 is not None:
            object.__setattr__(self, "p0", finite_array("p0", self.p0, shape=(2,)).reshape(2))


@dataclass(frozen=True)
class CoefficientFit:
    """Result of the linear fit (105).

    e_d, e_m: estimates; covariance: (2, 2) under noise R; sigma_e_d, sigma_e_m: its square roots;
    residual_rms: rms of the fitted position residual [m]; n_samples: positions used.
    """

    e_d: float
    e_m: float
    covariance: np.ndarray
    sigma_e_d: float
    sigma_e_m: float
    residual_rms: float
    n_samples: int
    noise_variance: float


def closed_form_basis(v0, omega, t, g: float = GRAVITY) -> np.ndarray:
    """M(t) of eq. (104): (..., T, 2, 2), columns the e_d and e_m parts of p(t) - p̃(t).

    v0: (..., 2); omega: (...); t: (T,) or (..., T) from the start [s].
    """
    zero = np.zeros(np.shape(omega))
    fi_d = broadcast_inputs(np.zeros(2), v0, omega, 1.0 + zero, zero)
    fi_m = broadcast_inputs(np.zeros(2), v0, omega, zero, 1.0 + zero)
    p_g, _ = gravity_only_eval(fi_d, t, g)
    col_d = closed_form_eval(fi_d, t, g)[0] - p_g  # eq. (99), (101) with C₁, D₁, C₂, D₂
    col_m = closed_form_eval(fi_m, t, g)[0] - p_g  # eq. (100), (102)
    return np.stack([col_d, col_m], axis=-1)


FIT_MODELS = ("closed_form", "rk4")  # model of p(t) in `fit_coefficients`
_FD_STEP = 1e-6  # central-difference step in (e_d, e_m) for the rk4 model's M(t)
_GN_MAX_ITER = 20  # Gauss-Newton iterations of the rk4 model (it converges in 3-4)
_GN_RTOL = 1e-9  # stop when |Δ(e_d, e_m)| < _GN_RTOL |(e_d, e_m)| + _GN_ATOL
_GN_ATOL = 1e-12


def _linearization(th: Throw, theta: np.ndarray, model: str, g: float):
    """M (n, 2, 2) and the right-hand side y (n, 2) with p̄ ≈ y-part: p̄_i - y_i = M_i θ.

    closed_form: p = p̃ + M θ exactly (eq. 104), y = p̃. rk4: p(θ) ≈ p(θ₀) + J (θ - θ₀), so
    M = J = ∂p/∂θ by central differences and y = p(θ₀) - J θ₀.
    """
    tau = th.t - th.t[0]
    p0 = th.positions[0] if th.p0 is None else th.p0
    assert th.v0 is not None  # fit_coefficients refuses a throw without v0 before this
    if model == "closed_form":
        M = closed_form_basis(th.v0, th.omega, tau, g)  # eqs. (99)-(102), (104)
        p_tilde, _ = gravity_only_eval(broadcast_inputs(p0, th.v0, 0.0, 0.0, 0.0), tau, g)
        return M, p_tilde
    steps = _FD_STEP * np.array([[0, 0], [1, 0], [-1, 0], [0, 1], [0, -1]])
    thetas = theta + steps  # (5, 2)
    fi = broadcast_inputs(p0, th.v0, th.omega, thetas[:, 0], thetas[:, 1])
    p, _ = integrate(fi, np.full(5, tau[-1]), FIT_MAX_STEP, g)(tau)  # (5, n, 2)
    J = np.stack([(p[1] - p[2]), (p[3] - p[4])], axis=-1) / (2 * _FD_STEP)  # (n, 2, 2)
    return J, p[0] - J @ theta


def fit_coefficients(throws: Throw | Sequence[Throw], noise_variance: float = PAPER_NOISE_VARIANCE,
                     g: float = GRAVITY, model: str = "closed_form") -> CoefficientFit:
    """e_d, e_m by the least squares (105) over one throw or several throws together.

    Each throw needs v0 and omega (omega = 1 fits the product e_m·ω). model "closed_form" is
    the paper's (105) on the closed form (85), one linear solve; it inherits the closed form's
    bias (about -6 % in e_d and -11 % in e_m over 0.42 s at 5 m/s, see docs/flight.md).
    model "rk4" solves the same least squares on the accurate model (35) by Gauss-Newton, with
    M(t) = ∂p/∂(e_d, e_m) of the RK4 prediction.
    The covariance accounts for the noise of p̄₀ when p⁽⁰⁾ = p̄₀ (every Δp_i then shares -ε₀):
    Cov = A⁻¹ B A⁻¹ with A = Σ MᵀM and B = R Σ (MᵀM + m mᵀ) over throws and coordinates,
    m = Σ_i M(t_i)ᵀ e_c; with p0 given, Cov = R A⁻¹.
    """
    throws = [throws] if isinstance(throws, Throw) else list(throws)
    if not throws:
        raise InputError("throws = [] must hold at least one throw")
    if model not in FIT_MODELS:
        raise InputError(f"model = {model!r} is not one of {list(FIT_MODELS)}")
    R = non_negative("noise_variance", noise_variance)
    for i, th in enumerate(throws):
        if th.v0 is None:
            raise InputError(f"throws[{i}].v0 = None: the linear fit (105) needs v⁽⁰⁾")
    theta = np.zeros(2)  # the closed form's solution is the rk4 model's starting point
    for _ in range(1 if model == "closed_form" else _GN_MAX_ITER + 1):
        lin_model = "closed_form" if not theta.any() else model
        A, rhs, B = np.zeros((2, 2)), np.zeros(2), np.zeros((2, 2))
        blocks = []
        for th in throws:
            M, y = _linearization(th, theta, lin_model, g)
            dp = th.positions - y  # Δp_i, eq. (105)
            MtM = np.einsum("ncj,nck->jk", M, M)
            A += MtM
            rhs += np.einsum("ncj,nc->j", M, dp)
            B += MtM
            if th.p0 is None:  # the noise of p̄₀ is shared by every Δp_i
                m = M.sum(axis=0)  # (2 coordinates, 2 coefficients)
                B += m.T @ m
            blocks.append((M, dp))
        if np.linalg.cond(A) > 1e12:
            raise InputError(f"the normal matrix Σ MᵀM = {A.tolist()} is singular: e_m cannot "
                             f"be fitted when omega = 0 in every throw")
        A_inv = np.linalg.inv(A)
        theta_new = A_inv @ rhs  # eq. (105)
        converged = lin_model == model and np.all(
            np.abs(theta_new - theta) < _GN_RTOL * np.abs(theta_new) + _GN_ATOL)
        theta = theta_new
        if converged:
            break
    cov = R * (A_inv @ B @ A_inv)
    res = np.concatenate([(dp - M @ theta).reshape(-1) for M, dp in blocks])
    n = sum(th.t.shape[0] for th in throws)
    return CoefficientFit(float(theta[0]), float(theta[1]), cov, float(np.sqrt(cov[0, 0])),
                          float(np.sqrt(cov[1, 1])), float(np.sqrt(np.mean(res**2))), n, R)


@dataclass(frozen=True)
class FlightFit:
    """Result of `fit_flights` for F flights with shared coefficients.

    p0, v0: (F, 2) state at each flight's first sample [m, m/s]; e_d: shared drag constant;
    k: shared product e_m·ω (or e_m when the spins were given);
    covariance: (2 + 4F, 2 + 4F) of (e_d, k, p0_1, v0_1, ...) under noise R = R (JᵀJ)⁻¹;
    sigma_e_d, sigma_k: its first two standard deviations; covariance_scaled: (JᵀJ)⁻¹ scaled by
    the residual variance instead of R; residual_rms: (F,) per flight [m]; success, message:
    from least_squares.
    """

    p0: np.ndarray
    v0: np.ndarray
    e_d: float
    k: float
    covariance: np.ndarray
    sigma_e_d: float
    sigma_k: float
    covariance_scaled: np.ndarray
    residual_rms: np.ndarray
    success: bool
    message: str


def _initial_state(t: np.ndarray, pos: np.ndarray, n_first: int = 12):
    """Start position and velocity from a quadratic fit of the first samples."""
    n = min(n_first, t.shape[0])
    coef = np.polyfit(t[:n], pos[:n], 2)  # (3, 2)
    return coef[2], coef[1]


def fit_flights(flights: Sequence[Throw], e_d0: float = 0.1, k0: float = 0.0,
                noise_variance: float = PAPER_NOISE_VARIANCE, g: float = GRAVITY,
                max_step: float = FIT_MAX_STEP, initial: FlightFit | None = None,
                spin_known: bool = False, loss: str = "linear",
                f_scale: float = 0.005) -> FlightFit:
    """Fit every flight's start state and shared coefficients (e_d, k) on the model (35).

    flights: Throws (v0 and p0 are ignored: the start state is estimated). spin_known False:
    k = e_m·ω, one product shared by all flights (spin not measured); True: k = e_m, and each
    flight uses its own Throw.omega. e_d0, k0: start values; initial: a previous fit of the
    same flights (or of a superset, reindexed by the caller) to start from. loss, f_scale [m]:
    as in scipy.optimize.least_squares ("soft_l1" makes the fit robust to outlying samples;
    the covariance is then that of the linearized problem at the solution).
    """
    flights = list(flights)
    if not flights:
        raise InputError("flights = [] must hold at least one flight")
    R = positive("noise_variance", noise_variance)
    F = len(flights)
    n_max = max(f.t.shape[0] for f in flights)
    tau = np.zeros((F, n_max))
    meas = np.zeros((F, n_max, 2))
    mask = np.zeros((F, n_max), dtype=bool)
    x0 = np.empty(2 + 4 * F)
    x0[:2] = (e_d0, k0) if initial is None else (initial.e_d, initial.k)
    for i, f in enumerate(flights):
        n = f.t.shape[0]
        tau[i, :n] = f.t - f.t[0]
        tau[i, n:] = tau[i, n - 1]
        meas[i, :n], meas[i, n:] = f.positions, f.positions[-1]
        mask[i, :n] = True
        if initial is None:
            p_init, v_init = _initial_state(tau[i, :n], f.positions)
        else:
            p_init, v_init = initial.p0[i], initial.v0[i]
        x0[2 + 4 * i: 6 + 4 * i] = np.concatenate([p_init, v_init])
    t_end = tau[:, -1].copy()
    zeros = np.zeros(F)
    omegas = np.array([f.omega for f in flights]) if spin_known else np.ones(F)

    def residuals(x):
        states = x[2:].reshape(F, 4)
        fi = broadcast_inputs(states[:, :2], states[:, 2:], omegas, x[0] + zeros, x[1] + zeros)
        p, _ = integrate(fi, t_end, max_step, g)(tau)  # (F, n_max, 2)
        return ((p - meas) * mask[..., None]).reshape(-1)

    sparsity = lil_matrix((F * n_max * 2, 2 + 4 * F), dtype=int)
    sparsity[:, :2] = 1
    for i in range(F):
        sparsity[i * n_max * 2:(i + 1) * n_max * 2, 2 + 4 * i: 6 + 4 * i] = 1
    sol = least_squares(residuals, x0, jac_sparsity=sparsity if F > 1 else None,
                        x_scale="jac", method="trf", loss=loss, f_scale=f_scale,
                        xtol=1e-12, ftol=1e-12, gtol=1e-12)
    J = sol.jac.toarray() if hasattr(sol.jac, "toarray") else np.asarray(sol.jac)
    JtJ_inv = np.linalg.pinv(J.T @ J)
    n_obs, n_par = 2 * int(mask.sum()), x0.shape[0]
    res = sol.fun.reshape(F, n_max, 2)
    s2 = float(np.sum(res**2) / max(n_obs - n_par, 1))
    rms = np.sqrt(np.sum(res**2, axis=(1, 2)) / (2 * mask.sum(axis=1)))
    states = sol.x[2:].reshape(F, 4)
    cov = R * JtJ_inv
    return FlightFit(p0=states[:, :2].copy(), v0=states[:, 2:].copy(), e_d=float(sol.x[0]),
                     k=float(sol.x[1]), covariance=cov, sigma_e_d=float(np.sqrt(cov[0, 0])),
                     sigma_k=float(np.sqrt(cov[1, 1])), covariance_scaled=s2 * JtJ_inv,
                     residual_rms=rms, success=bool(sol.success), message=str(sol.message))
