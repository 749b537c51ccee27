"""The batting planner: Sections 4-7 and Algorithm 1 of Jia, Gardner, Mu (IJRR 2019).

- `boundary`: the objects' boundaries γ(s) and the contact samples (Section 4.3);
- `poses`: feasible poses (φ1, φ2) by the IK (47)-(48) with (44), (49) (Section 4);
- `states`: the sixteen constraints of Fig. 10 on ξ = (φ1, φ2, ω1, ω2) at one t*, and step 2
  of Section 6 (ω1 by bisection on the task constraint (53)) batched over cells;
- `search`: the paper's search (steps 1-3, tracking of [η_a, η_b], choice (65)) and the whole
  region Ξ at a fine resolution with its own choice rule;
- `planner`: one replanning cycle of Algorithm 1, `Planner(config).plan(estimate, arm, t0)`
  returning a `Plan` or a `NoPlan` with its `Reason`;
- `loop`: Algorithm 1's outer loop, `Replanner` (the running trajectories between frames);
- `types`, `settings`: the typed values and the settings.
"""

from wambat.planning.loop import Replanner
from wambat.planning.planner import Planner, PlannerConfig
from wambat.planning.settings import PlannerSettings
from wambat.planning.types import (
    ArmState,
    ArmTrajectory,
    NoPlan,
    ObjectState,
    Plan,
    PredictedObject,
    Reason,
)

__all__ = [
    "ArmState",
    "ArmTrajectory",
    "NoPlan",
    "ObjectState",
    "Plan",
    "Planner",
    "PlannerConfig",
    "PlannerSettings",
    "PredictedObject",
    "Reason",
    "Replanner",
]
