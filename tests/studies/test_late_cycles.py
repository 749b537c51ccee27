"""The late-cycle diagnosis (`wambat.studies.late_cycles`): its counts nest, agree with the
planner where it planned, and name the constraint that emptied Ξ."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from tests.planning.helpers import SCENARIOS, at_rest, planner, scenario_spaces, true_state
from wambat.planning import ArmState
from wambat.studies.late_cycles import (
    Cycle,
    CycleDiagnosis,
    TStarCells,
    diagnose,
    jerk_limited,
    nearest_found,
    scan,
    summarize,
)


def _cells(swing: int, unstopped: int, box: int, stage: str = "cells") -> TStarCells:
    return TStarCells(0.5, 0.2, stage, 100, swing, unstopped, box, -1, {}, math.nan)


@pytest.mark.parametrize("tries, verdict", [
    ((_cells(0, 0, 0), _cells(0, 0, 0)), "beyond_velocity_limits"),
    ((_cells(0, 0, 0), _cells(0, 0, 3)), "swing"),
    ((_cells(0, 2, 3), _cells(0, 0, 0)), "stop_band"),
    ((_cells(0, 0, 0), _cells(1, 2, 3)), "found"),
    ((_cells(0, 0, 0, "no_pose"),), "no_pose"),
    ((), "no_pose"),
])
def test_verdict_names_the_first_constraint_that_empties(tries, verdict):
    assert CycleDiagnosis(0.3, "NO_TASK", "", True, tries).verdict == verdict


def _nested(d: CycleDiagnosis, tau_p: float) -> None:
    assert d.tries
    for t in d.tries:
        assert t.swing <= t.unstopped <= t.box <= t.cells
        assert t.tau == pytest.approx(t.t_star - d.t0 - tau_p, abs=1e-12)


def test_a_planned_cycle_has_swing_cells_at_its_batting_time(arm):
    pl = planner(arm, "pingpong", "board", 2.5, mode="region", inertia="arm",
                 contact_samples=30, omega2_samples=30)
    state = true_state("pingpong", 0.2, batting_point=(0.30, 0.40))
    result = pl.plan(state, at_rest(0.2), 0.2)
    assert result.found
    d = diagnose(pl, Cycle(0.2, state, at_rest(0.2), result))
    assert d.reason == "PLAN" and not d.after_plan
    _nested(d, pl.config.tau_p)
    planned = [t for t in d.tries if abs(t.t_star - result.t_star) < 1e-9]
    assert len(planned) == 1 and planned[0].swing > 0
    assert d.verdict == "found"
    cells = scan(pl, Cycle(0.2, state, at_rest(0.2), result), 0.02)
    assert [round((c.t_star - d.t_init) / 0.01) for c in cells] == [-2, -1, 0, 1, 2]
    assert nearest_found(cells, d.t_init) <= abs(result.t_star - d.t_init) + 1e-9
    assert nearest_found((), d.t_init) == math.inf
    assert summarize([d]) == {"cycles": 1, "later": 0, "verdicts_later": {},
                              "verdicts_first": {"found": 1}}


def test_an_arm_running_the_wrong_way_is_the_swing_not_the_velocity_box(arm):
    """J2 at +4 rad/s and accelerating: no ω2 the square needs is reachable by τ, although
    states within Ω1 × Ω2 send it to the net."""
    pl = planner(arm, "square", "net", 2.7, mode="region", inertia="arm")
    state = true_state("square", 0.2, omega=-2.0, batting_point=(0.40, 0.60))
    moving = ArmState(t=0.2, angle=np.array([0.0, 1.6]), velocity=np.array([0.0, 4.0]),
                      acceleration=np.array([0.0, 50.0]))
    result = pl.plan(state, moving, 0.2)
    assert not result.found
    d = diagnose(pl, Cycle(0.2, state, moving, result))
    _nested(d, pl.config.tau_p)
    assert d.reason == result.reason.name
    assert all(t.swing == 0 and t.unstopped == 0 for t in d.tries)
    assert any(t.box > 0 for t in d.tries)
    assert d.verdict == "swing"


def test_jerk_limited_counts_what_a_jerk_limited_swing_reaches(arm):
    space = scenario_spaces(arm, SCENARIOS[0])[0]      # the ball from rest, τ ≈ 0.5 s
    limits = tuple(replace(arm.limits[k], angle=(-math.pi, math.pi)) for k in range(2))
    pose = np.array([0])
    assert jerk_limited(space, limits, pose, np.array([0.5]), np.array([0.2])) == 1
    short = replace(space, tau=0.01)   # 1.6 rad/s on J1 in 10 ms: beyond Ψ1 = ±8 rad/s²
    assert jerk_limited(short, limits, pose, np.array([0.0]), np.array([1.6])) == 0
