"""Hybrid motion estimation of the flying object (Section 3.2, Appendices D and G, §9.1).

- `ekf`: the flight EKF of Appendix D on filterpy (state p, v; optionally e_d, e_m too);
- `propagation`: its continuous-discrete propagation, eqs. (88)-(91), by fixed-step RK4;
- `convergence`: the test of Algorithm 1 line 6;
- `spin`: the object's rotation and angular velocity by quadratic least squares (Section 3.2);
- `hybrid`: `HybridEstimator`, EKF plus the angle fit of `spin`, called per frame.

The studies of the estimator (online coefficients, process noise, the Fig. 5-style report) are
in `wambat.studies`; synthetic flights in `wambat.sim.synthetic`.
"""

from wambat.estimation.convergence import ConvergenceCriterion, ConvergenceReport
from wambat.estimation.ekf import (
    DEFAULT_GATE_CHI2,
    EKFSettings,
    FilterCounters,
    FilterStep,
    FlightEKF,
    FrameStatus,
    initial_state,
)
from wambat.estimation.hybrid import (
    Estimate,
    HybridEstimator,
    HybridSettings,
    PredictedState,
    PredictionStatus,
    SpinCounters,
)
from wambat.estimation.propagation import (
    DEFAULT_MAX_STEP,
    MAX_HORIZON,
    flight_derivatives,
    propagate,
)

__all__ = [
    "DEFAULT_GATE_CHI2",
    "DEFAULT_MAX_STEP",
    "ConvergenceCriterion",
    "ConvergenceReport",
    "EKFSettings",
    "Estimate",
    "FilterCounters",
    "FilterStep",
    "FlightEKF",
    "FrameStatus",
    "MAX_HORIZON",
    "HybridEstimator",
    "HybridSettings",
    "PredictedState",
    "PredictionStatus",
    "SpinCounters",
    "flight_derivatives",
    "initial_state",
    "propagate",
]
