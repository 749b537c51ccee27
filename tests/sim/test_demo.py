"""`wambat demo`: short closed-loop campaigns for the three objects (the table, the episodes,
the plots, the JSON; a miss is not an error), and `--single`, which chains every layer for
real on one throw: it must find a plan whose true outcome hits the board."""

from __future__ import annotations

import json
from types import SimpleNamespace

import pytest

from tests.sim.test_closed_loop import StillBatPlanner
from wambat.cli import main
from wambat.errors import InputError
from wambat.sim.demo import DemoSettings, run_demo
from wambat.sim.demo_campaigns import DemoCampaigns, run_demo_campaigns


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


class _NeverPlans:
    """TEST DOUBLE planner: no plan, ever (the still bat above is written for the ball)."""

    def __init__(self, arm, obj, target):
        pass

    def plan(self, estimate, arm_state, t0):
        return SimpleNamespace(found=False, reason="NO_TASK")


def _stand_in(arm, obj, target):
    return (StillBatPlanner if obj.name == "pingpong" else _NeverPlans)(arm, obj, target)


def test_demo_campaigns_write_the_table_episodes_and_plots(tmp_path):
    """A tiny demo (2 throws of two objects, TEST DOUBLE planners, one process): one row per
    object whose counts add up, each object's campaign folder complete, the table in
    summary.json and as text."""
    table = run_demo_campaigns(DemoCampaigns(throws=2, seed=0, workers=1,
                                             objects=("pingpong", "dumbbell")),
                               tmp_path, progress=False, planner_factory=_stand_in)
    rows = {r["object"]: r for r in table["campaigns"]}
    assert list(rows) == ["pingpong", "dumbbell"]
    assert rows["pingpong"]["target"] == "board" and rows["dumbbell"]["target"] == "pins"
    for name, row in rows.items():
        assert row["throws"] == 2
        assert row["successes"] + sum(row["failures"].values()) == 2
        lo, hi = row["wilson_95"]
        assert 0.0 <= lo <= row["success_rate"] <= hi <= 1.0
        folder = tmp_path / name
        lines = (folder / "episodes.jsonl").read_text().splitlines()
        assert [json.loads(x)["index"] for x in lines] == [0, 1]
        assert json.loads((folder / "summary.json").read_text())["throws"] == 2
        assert (folder / "outcome.png").stat().st_size > 5_000
        assert f"{row['successes']:>3}/2" in table["table"]
    written = json.loads((tmp_path / "summary.json").read_text())
    assert [r["object"] for r in written["campaigns"]] == ["pingpong", "dumbbell"]
    assert rows["dumbbell"]["failures"] == {"no_feasible_state": 2}
    assert written["campaigns"][1]["paper_robot"] == {"successes": 27, "throws": 182,
                                                      "rate": 27 / 182}


def test_demo_command_runs_a_campaign_and_a_miss_is_not_an_error(tmp_path, capsys):
    """`wambat demo` with the real planner on one ball throw: exit status 0 whatever the
    outcome, the table on stdout, the files under --out."""
    status = main(["demo", "--quiet", "--throws", "1", "--objects", "pingpong", "--seed", "14",
                   "--workers", "1", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert status == 0
    assert "pingpong" in out and "board" in out and "/1" in out
    assert (tmp_path / "pingpong" / "episodes.jsonl").exists()
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["configuration"] == "best" and summary["online_coefficients"] is True
    assert "online e_d, e_m" in out
    episode = json.loads((tmp_path / "pingpong" / "summary.json").read_text())
    assert episode["online_coefficients"] is True       # the best configuration, as `campaign`


@pytest.mark.parametrize(("argv", "message"), [
    (["--objects", "ball"], "objects = ['ball'] must be among"),
    (["--target-x", "2.5"], "applies to --single only"),
    (["--single", "--target-x", "9"], "--target-x = 9.0 must lie in"),
    (["--single", "--throws", "5"], "--throws applies to the campaigns, not to --single"),
    (["--objects", ""], "objects = [] must be among"),
])
def test_demo_command_refuses_bad_arguments(tmp_path, capsys, argv, message):
    assert main(["demo", "--quiet", "--out", str(tmp_path), *argv]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "summary.json").exists()
