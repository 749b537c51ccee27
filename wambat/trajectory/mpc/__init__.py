"""Model-predictive swings: a QP over the remaining swing solved with OSQP, re-planned per cycle.

- `generator`: `ArmMpc` and `MpcGenerator`, the trajectory interface over the QP;
- `qp`, `qp_types`: the swing QP (`SwingQP`), its settings, inputs and results;
- `osqp_problem`: OSQP 1.x's extension object behind one small class;
- `buckets`: one QP per horizon bucket, so that re-plans keep their factorization;
- `warm_start`, `active_set`: the warm start, and the exact primal-dual active-set start;
- `spline`: the jerk spline a QP solution stands for and its exact limit check;
- `kernels`: the compiled (numba) kernels these modules share.
"""

from wambat.trajectory.mpc.generator import (
    ArmMpc,
    ArmPlan,
    JerkSpline,
    MpcGenerator,
    MpcStatus,
    QPResult,
    QPStatus,
    SwingQP,
    SwingQPSettings,
    TorqueRows,
    knot_grid,
    segment_margins,
    spline_violations,
)

__all__ = [
    "ArmMpc",
    "ArmPlan",
    "JerkSpline",
    "MpcGenerator",
    "MpcStatus",
    "QPResult",
    "QPStatus",
    "SwingQP",
    "SwingQPSettings",
    "TorqueRows",
    "knot_grid",
    "segment_margins",
    "spline_violations",
]
