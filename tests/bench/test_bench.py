"""Fast pieces of the benchmark commands (`wambat bench ...`; the full runs take minutes)."""

from __future__ import annotations

import numpy as np

from wambat.bench import _trajectory_dynamics as dyn
from wambat.trajectory.mpc.generator import SwingQPSettings


def test_mpc_grid_figures_describe_the_full_horizon_qp(arm):
    """`wambat bench trajectory` reports the full-horizon QP's size: 301 knots at 2 ms over
    0.6 s, 2 × (3 · 301 + 300) variables, and with the torque rows 2 · 301 rows more than
    the dynamics and box rows (it crashed on the horizon buckets before)."""
    grid = dyn.grid_figures(arm, SwingQPSettings())
    assert grid["knots"] == 301 and grid["knot_spacing_s"] == 0.002
    assert grid["variables"] == 2 * (3 * 301 + 300)
    assert grid["constraints_with_torque"] == 2 * 300 * 3 + grid["variables"] + 2 * 301


def test_replan_figures_count_the_cycles_and_their_starts(arm):
    """A short `_replan` run (5 warm re-plans, noisy terminal) reports 5 cycles, their
    statuses, times and how each OSQP was started; with the exact warm start in place every
    solved cycle here starts at the optimum and takes one iteration."""
    rep = dyn._replan(arm, dyn.START, dyn.TERMINAL, dyn.TAU, 5, noise=1.0)
    assert rep["cycles"] == 5 and sum(rep["warm_statuses"].values()) == 5
    assert rep["warm_starts"].get("exact", 0) == rep["warm_solved"] == 5
    assert rep["warm_iterations"]["max"] == 1
    assert np.isfinite(rep["warm_wall_s"]["median"]) and rep["warm_wall_s"]["median"] > 0
