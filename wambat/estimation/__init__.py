"""Hybrid motion estimation of the flying object (Section 3.2, Appendices D and G, §9.1).

- `ekf`: the flight EKF of Appendix D on filterpy (state p, v; optionally e_d, e_m too);
- `propagation`: its continuous-discrete propagation, eqs. (88)-(91), by fixed-step RK4;
- `convergence`: the test of Algorithm 1 line 6;
- `hybrid`: `HybridEstimator`, EKF plus the angle fit of `wambat.spin`, called per frame;
- `coefficients`: e_d, e_m online (augmented EKF) vs the offline fits of `wambat.fitting`;
- `report`, `studies`: the Fig. 5-style figure and the measured studies behind docs/estimation.md;
- `synthetic`: synthetic flights with noisy measurements for tests, plots and benchmarks.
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
    Prediction,
    SpinCounters,
)
from wambat.estimation.propagation import DEFAULT_MAX_STEP, flight_derivatives, propagate
from wambat.estimation.synthetic import SyntheticFlight, random_launch, synthetic_flight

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
    "HybridEstimator",
    "HybridSettings",
    "Prediction",
    "SpinCounters",
    "SyntheticFlight",
    "flight_derivatives",
    "initial_state",
    "propagate",
    "random_launch",
    "synthetic_flight",
]
