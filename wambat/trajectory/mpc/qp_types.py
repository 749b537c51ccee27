"""The swing QP's settings, inputs and results, and the knot grid they share
(`wambat.trajectory.mpc.qp.SwingQP`; re-exported there)."""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from wambat.validate import non_negative, positive, positive_int

__all__ = ["MIN_INTERVALS", "QPResult", "QPStatus", "SwingQPSettings", "TorqueRows",
           "knot_grid", "lead_in", "segment_margins"]


class QPStatus(enum.Enum):
    """Why a swing QP did or did not give a solution."""

    SOLVED = "solved"
    INFEASIBLE = "infeasible"            # OSQP proved the constraints cannot all be met
    MAX_ITERATIONS = "max_iterations"    # OSQP stopped before converging
    TIME_LIMIT = "time_limit"            # OSQP ran out of its time budget
    SOLVER_ERROR = "solver_error"        # any other OSQP status
    HORIZON_TOO_SHORT = "horizon_too_short"  # fewer than MIN_INTERVALS intervals before t*


@dataclass(frozen=True)
class SwingQPSettings:
    """Parameters of the swing QP."""

    control_period: float = 0.002     # [s] libbarrett's 500 Hz loop
    knot_periods: int = 1             # b: knots every b control periods (Δ = b · period)
    max_horizon: float = 0.6          # [s] longest remaining swing; fixes the QP's size
    jerk_weight: float = 1.0          # w_j of Σ (jerk / J_max)² Δ
    acceleration_weight: float = 0.1  # w_a of Σ (θ̈ / Ψ_max)² Δ
    eps: float = 1e-3                 # OSQP eps_abs = eps_rel
    max_iter: int = 4000              # OSQP iterations per solve
    time_limit: float = 0.0           # [s] OSQP time budget per solve (0: none)
    rho: float = 0.01                 # OSQP's initial step size (adaptive afterwards)
    time_unit: float = 0.01           # [s] T of the variable scaling

    def __post_init__(self) -> None:
        positive("control_period", self.control_period)
        positive("max_horizon", self.max_horizon)
        positive("jerk_weight", self.jerk_weight)
        positive("eps", self.eps)
        positive("rho", self.rho)
        positive("time_unit", self.time_unit)
        non_negative("acceleration_weight", self.acceleration_weight)
        positive_int("max_iter", self.max_iter)
        non_negative("time_limit", self.time_limit)
        positive_int("knot_periods", self.knot_periods)

    @property
    def knot_spacing(self) -> float:
        """Δ [s]: time between knots, a multiple of the control period."""
        return self.knot_periods * self.control_period

    @property
    def intervals(self) -> int:
        """M: the fixed number of intervals of the QP."""
        return int(math.ceil(self.max_horizon / self.knot_spacing - 1e-9))


@dataclass(frozen=True)
class TorqueRows:
    """Joint torques linearized about a reference plan at the knots 0..M.

    tau: (M+1, 2) τ(x̄) [N m]; d_angle, d_velocity, d_acceleration: (M+1, 2, 2) ∂τ/∂(θ, θ̇, θ̈)
    (row: torque, column: joint); reference: (2, M+1, 3) the states x̄ linearized about;
    margin: (2,) [N m] by which the rows shrink the torque ranges (the excess between knots
    and the linearization error found by the exact check).
    """

    tau: np.ndarray
    d_angle: np.ndarray
    d_velocity: np.ndarray
    d_acceleration: np.ndarray
    reference: np.ndarray
    margin: np.ndarray


@dataclass(frozen=True)
class QPResult:
    """Outcome of one QP solve.

    knots: (K, n + 1, 3) (θ, θ̇, θ̈) at the knots s..M (t_a + h0, then every Δ up to t*),
    straight from OSQP; lead_in: h0 [s]; both meaningful only if solved.
    """

    status: QPStatus
    iterations: int     # OSQP iterations
    solve_time: float   # [s] OSQP's update (incl. any refactorization) + solve time
    knots: np.ndarray
    lead_in: float
    jerks: np.ndarray | None = None   # (K, n) OSQP's jerks on the intervals s..M−1 [rad/s³]


# The exact rebuild meets φ, ω and keeps θ̈ at t* by moving the free jerks: it needs at least
# three full intervals (6 ms at 2 ms knots); a shorter swing is HORIZON_TOO_SHORT (the arm
# keeps following its plan, as in Algorithm 1 close to t*). With fewer, the 3 × 3 system of
# the least-norm correction is singular (found in review: NaN knots reported solved).
MIN_INTERVALS = 3

def knot_grid(tau: float, spacing: float) -> tuple[int, float]:
    """(n, h0): n full intervals of length Δ end at t*, after a lead-in of h0 ∈ [0, Δ) [s]."""
    n = int(math.floor(tau / spacing + 1e-9))
    h0 = tau - n * spacing
    return n, (h0 if h0 > 1e-12 else 0.0)


def segment_margins(h: float, acceleration: float, jerk: float) -> tuple[float, float]:
    """How far θ and θ̇ can overshoot their knot values within one segment of length h [s].

    θ̈ is linear on a segment, so θ̇ peaks inside only where θ̈ crosses 0, at most J h²/8
    above the larger end value; θ peaks where θ̇ crosses 0, at most Ψ h²/8 + J h³/48 above
    (|θ̇| ≤ Ψ d + J d²/2 within d ≤ h/2 of the nearer end). Returns (angle, velocity).
    """
    return acceleration * h**2 / 8.0 + jerk * h**3 / 48.0, jerk * h**2 / 8.0


def lead_in(start: np.ndarray, jerk: np.ndarray, h0: np.ndarray | float) -> np.ndarray:
    """(..., 3) state after h0 [s] of constant jerk (...) from start (..., 3) (θ, θ̇, θ̈)."""
    th, om, al = start[..., 0], start[..., 1], start[..., 2]
    return np.stack([th + om * h0 + al * h0**2 / 2 + jerk * h0**3 / 6,
                     om + al * h0 + jerk * h0**2 / 2, al + jerk * h0], axis=-1)
