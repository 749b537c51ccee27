"""When the estimate "has converged enough" to start planning (Algorithm 1, line 6).

The paper starts its predictions 0.14-0.17 s after a throw, "when the estimates had converged
well enough" (Section 3.1.1), without a formula. Here the estimate has converged when all of

1. the EKF has corrected at least `min_updates` frames since its (re)initialisation;
2. the largest position standard deviation, √max(P_xx, P_yy), is below `max_position_sigma`
   and the largest velocity one below `max_velocity_sigma` (posterior covariance);
3. the filter agrees with its measurements: the mean normalized innovation squared (NIS) of
   the last `nis_window` corrected frames is below χ²_{2W}(p)/W (p = `nis_probability`,
   W = `nis_window`): a mean that high happens by chance with probability 1 - p only;
4. when the spin is tracked, the angular velocity's standard deviation from the fit is below
   `max_omega_sigma` and at least `min_spin_frames` angles are in the fit.

The defaults make the flag flip about 19-22 frames (0.13-0.16 s at 142 fps) after the first
detection at the paper's noise, matching its 0.14-0.17 s (tests/estimation/test_estimation.py).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.stats import chi2

from wambat.validate import in_closed, positive

__all__ = ["ConvergenceCriterion", "ConvergenceReport"]


@dataclass(frozen=True)
class ConvergenceReport:
    """Outcome of the criterion for one estimate, with the numbers it compared."""

    converged: bool
    failing: tuple[str, ...]     # names of the conditions that do not hold
    n_updates: int
    position_sigma: float        # [m]
    velocity_sigma: float        # [m/s]
    nis_mean: float              # mean NIS over the window (nan if too few)
    nis_limit: float
    omega_sigma: float           # [rad/s] (nan when spin is not tracked)


@dataclass(frozen=True)
class ConvergenceCriterion:
    """Thresholds of the convergence test (see the module docstring)."""

    min_updates: int = 15
    max_position_sigma: float = 2.0e-3   # [m]
    max_velocity_sigma: float = 2.0e-2   # [m/s]
    nis_window: int = 10
    nis_probability: float = 0.999
    max_omega_sigma: float = 1.0         # [rad/s]
    min_spin_frames: int = 15

    def __post_init__(self):
        positive("min_updates", self.min_updates)
        positive("max_position_sigma", self.max_position_sigma)
        positive("max_velocity_sigma", self.max_velocity_sigma)
        positive("nis_window", self.nis_window)
        in_closed("nis_probability", self.nis_probability, 0.5, 1.0 - 1e-12)
        positive("max_omega_sigma", self.max_omega_sigma)
        positive("min_spin_frames", self.min_spin_frames)

    @cached_property
    def nis_limit(self) -> float:
        """Upper bound on the window's mean NIS: χ²_{2W}(p) / W (2 measured coordinates)."""
        w = int(self.nis_window)
        return float(chi2.ppf(self.nis_probability, 2 * w) / w)

    def check(self, P: np.ndarray | None, n_updates: int, recent_nis: Sequence[float],
              omega_sigma: float | None = None, spin_frames: int = 0) -> ConvergenceReport:
        """Apply the criterion to a posterior covariance P (n, n) (None: not initialized).

        recent_nis: NIS of the latest corrected frames (oldest first); omega_sigma: σ of ω_o
        from the spin fit, None when the spin is not tracked (condition 4 then holds).
        """
        failing = []
        if P is None:
            pos_sig = vel_sig = math.inf
        else:
            d = np.diag(P)
            pos_sig, vel_sig = math.sqrt(max(d[0], d[1])), math.sqrt(max(d[2], d[3]))
        if n_updates < self.min_updates:
            failing.append("min_updates")
        if not pos_sig <= self.max_position_sigma:
            failing.append("position_sigma")
        if not vel_sig <= self.max_velocity_sigma:
            failing.append("velocity_sigma")
        w = int(self.nis_window)
        window = list(recent_nis)[-w:]
        nis_mean = float(np.mean(window)) if len(window) == w else math.nan
        if not nis_mean <= self.nis_limit:
            failing.append("nis")
        if omega_sigma is not None:
            if not omega_sigma <= self.max_omega_sigma:
                failing.append("omega_sigma")
            if spin_frames < self.min_spin_frames:
                failing.append("min_spin_frames")
        return ConvergenceReport(
            converged=not failing, failing=tuple(failing), n_updates=int(n_updates),
            position_sigma=pos_sig, velocity_sigma=vel_sig, nis_mean=nis_mean,
            nis_limit=self.nis_limit,
            omega_sigma=math.nan if omega_sigma is None else float(omega_sigma))
