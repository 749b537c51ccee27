"""The paper's quartic joint trajectories (59) with their exact range checks (60)-(64).

- `generator`: the quartic's coefficients, extrema and the `QuarticGenerator` of the
  trajectory interface;
- `reachable`: the exact reachable angle and velocity sets of Section 6 with a NumPy
  reference path, and `reachable_numba` its compiled twin (the planner's batch path).
"""

from wambat.trajectory.quartic.generator import (
    BACKENDS,
    QuarticExtrema,
    QuarticGenerator,
    QuarticTrajectory,
    check,
    check_one,
    coefficients,
    extrema,
    plan,
    reachable_angles,
    reachable_velocities,
    resolve_backend,
)

__all__ = [
    "BACKENDS",
    "QuarticExtrema",
    "QuarticGenerator",
    "QuarticTrajectory",
    "check",
    "check_one",
    "coefficients",
    "extrema",
    "plan",
    "reachable_angles",
    "reachable_velocities",
    "resolve_backend",
]
