"""`wambat plan --json`: the issue's keys, a plan for the demo's throw, errors at the door."""

from __future__ import annotations

import json

import pytest

from wambat.cli import main

STATE = "2.7893,0.9253,-5.2069,1.7351"   # the demo's ball at t0 = 0.2 s


def test_plan_json_has_the_issues_keys_and_crosses_the_target(capsys):
    code = main(["plan", "--state", STATE, "--t0", "0.2", "--target-x", "2.5", "--mode",
                 "region", "--contact-samples", "16", "--omega2-samples", "16", "--json",
                 "--quiet"])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("found", "reason", "t_star", "phi", "omega", "side", "contact_point", "normal",
                "object_at_t_star", "object_after_impact", "target_point",
                "predicted_crossing", "mode", "predictor", "generator", "inertia", "e_d",
                "e_m", "e", "mu"):
        assert key in out, key
    assert out["found"] and out["side"] in ("front", "back")
    assert set(out["object_at_t_star"]) == {"position", "velocity", "angle", "spin"}
    assert abs(out["predicted_crossing"][1] - out["target_point"][1]) < 1e-3
    assert out["predicted_crossing"][0] == pytest.approx(2.5)


def test_plan_rejects_a_short_state(capsys):
    assert main(["plan", "--state", "1,2,3"]) == 2
    assert "must have 4 or 6 comma-separated numbers" in capsys.readouterr().err
