"""The demo chains every layer for real: it must find a plan whose true outcome hits the board."""

from __future__ import annotations

import json

import pytest

from wambat.errors import InputError
from wambat.sim.demo import DemoSettings, run_demo


def test_demo_plans_a_feasible_swing_that_hits_the_board(tmp_path):
    summary = run_demo(DemoSettings(), tmp_path, progress=False)
    assert summary["perception"]["detected"] == summary["perception"]["frames"]
    # the estimate at the planning frame is within a few σ of the truth
    seen = summary["perception"]
    assert seen["position_error_mm"] < 5 * max(seen["position_sigma_mm"])
    plan = summary["plan"]
    assert plan["found"] and abs(plan["predicted_miss_m"]) < 1e-3
    assert plan["mode"] == "region" and plan["t_star"] > summary["scenario"]["plan_time_s"]
    for joint in summary["swing"]["joints"]:
        assert joint["dense_check_passes"]
        # ruckig, allowed the quartic's own peak jerk, reaches the same state no later
        assert joint["ruckig_min_duration_s"]["jerk_as_quartic"] <= summary["swing"]["tau_s"] + 1e-9
        assert joint["samples"] >= 10_000 * summary["swing"]["tau_s"]
    assert summary["swing"]["torque_within_limits"]
    outcome = summary["outcome"]
    assert abs(outcome["contact_gap_mm"]) < 10.0  # the ball is where the bat meets it
    assert outcome["hit_board"] and abs(outcome["miss_dy_m"]) < 0.12
    written = json.loads((tmp_path / "summary.json").read_text())
    assert written["plan"]["found"] and (tmp_path / "scene.png").stat().st_size > 10_000


def test_demo_rejects_an_unknown_target(tmp_path):
    with pytest.raises(InputError, match=r"target = 'moon' must be one of"):
        run_demo(DemoSettings(target="moon"), tmp_path, progress=False)
