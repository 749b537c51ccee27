"""Campaigns: reproducible by seed across worker counts, Wilson interval, outputs, bad input.

The planner is the still-bat TEST DOUBLE of test_closed_loop (the real planner's cycles take
about a second each here, too slow for the suite).
"""

from __future__ import annotations

import json

import pytest

from tests.sim.test_closed_loop import StillBatPlanner
from wambat.errors import InputError
from wambat.sim.campaign import CampaignSettings, run_campaign, wilson_interval
from wambat.sim.closed_loop import EpisodeSettings


def test_wilson_interval_matches_scipy():
    """Against scipy's binomtest(...).proportion_ci(method="wilson") (an independent code)."""
    from scipy.stats import binomtest

    for k, n in ((23, 46), (27, 182), (0, 10), (10, 10), (12, 59)):
        ref = binomtest(k, n).proportion_ci(0.95, method="wilson")
        lo, hi = wilson_interval(k, n)
        assert lo == pytest.approx(ref.low, abs=1e-12) and hi == pytest.approx(ref.high, abs=1e-12)


def test_same_seed_same_numbers_whatever_the_workers(tmp_path):
    """Throw k's record is identical with 1 and 2 worker processes (per-throw seeds)."""
    s1 = CampaignSettings(EpisodeSettings("pingpong", "board"), throws=2, seed=4, workers=1)
    s2 = CampaignSettings(EpisodeSettings("pingpong", "board"), throws=2, seed=4, workers=2)
    a = run_campaign(s1, progress=False, planner_factory=StillBatPlanner)
    b = run_campaign(s2, out=tmp_path, progress=False, planner_factory=StillBatPlanner)
    assert [e.record() for e in a.episodes] == [
        {**json.loads(line), "series_file": None}
        for line in (tmp_path / "episodes.jsonl").read_text().splitlines()]
    sa, sb = a.summary(), b.summary()
    for key in ("successes", "failures", "redraws", "wilson_95"):
        assert sa[key] == sb[key]
    assert (tmp_path / "outcome.png").stat().st_size > 0
    assert json.loads((tmp_path / "summary.json").read_text())["throws"] == 2


_RAN_HERE: list[int] = []   # the throws this process ran (a forked worker appends to its copy)
_ONE = None


def _recorded(job):
    _RAN_HERE.append(job[2])
    return _ONE(job)


def test_throw_0_runs_here_before_the_workers_start(monkeypatch):
    """With 2 processes, the calling process runs throw 0 (compiling numba's kernels once)
    and forked workers the rest: the throws this process ran are exactly [0]."""
    global _ONE
    import wambat.sim.campaign as campaign

    _ONE = campaign._one
    _RAN_HERE.clear()
    monkeypatch.setattr(campaign, "_one", _recorded)
    s = CampaignSettings(EpisodeSettings("pingpong", "board"), throws=3, seed=4, workers=2)
    r = run_campaign(s, progress=False, planner_factory=StillBatPlanner)
    assert _RAN_HERE == [0]
    assert [e.index for e in r.episodes] == [0, 1, 2]


def test_dask_cluster_gives_the_in_process_numbers():
    """A local dask.distributed cluster with two worker processes = the in-process run."""
    distributed = pytest.importorskip("distributed")
    s = CampaignSettings(EpisodeSettings("pingpong", "board"), throws=2, seed=9, workers=1)
    here = run_campaign(s, progress=False, planner_factory=StillBatPlanner)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None, host="127.0.0.1") as cluster, \
            distributed.Client(cluster) as client:
        there = run_campaign(s, progress=False, planner_factory=StillBatPlanner,
                             scheduler=client)
    assert there.workers == 2
    assert [e.record() for e in here.episodes] == [e.record() for e in there.episodes]


def test_bad_campaign_settings_are_named():
    with pytest.raises(InputError, match="'pins' is batted with 'dumbbell'"):
        CampaignSettings(EpisodeSettings("pingpong", "pins"))
    with pytest.raises(InputError, match="throws"):
        CampaignSettings(throws=0)
    with pytest.raises(InputError, match="camera_mode"):
        EpisodeSettings(camera_mode="infrared")


@pytest.mark.parametrize("argv, message", [
    (["--throws", "0"], "--throws"),
    (["--object", "frisbee"], "--object"),
    (["--noise", "wind=1"], "wind"),
    (["--noise", "camera"], "NAME=FACTOR"),
    (["--target", "pins"], "batted with"),
    (["--planner", "inertia=moon"], "inertia"),
    (["--planner", "torque_check=maybe"], "true or false"),
    (["--compare", "paper,worst"], "--compare"),
    (["--sweep", "camera"], "NAME=F1,F2"),
    (["--sweep", "camera=0,x"], "not a number"),
])
def test_bad_cli_arguments_give_clear_errors(argv, message, capsys):
    from wambat.cli import main

    assert main(["campaign", "--quiet", *argv]) == 2
    assert message in capsys.readouterr().err


def test_rings_campaign_plot(tmp_path):
    """The rings target: the landing point is judged and the Fig. 16-like plot is written."""
    s = CampaignSettings(EpisodeSettings("pingpong", "rings"), throws=1, seed=2, workers=1)
    r = run_campaign(s, out=tmp_path, progress=False, planner_factory=StillBatPlanner)
    rec = json.loads((tmp_path / "episodes.jsonl").read_text())
    assert rec["target"]["kind"] == "rings" and rec["target"]["position"][0] == 2.8321
    assert (tmp_path / "outcome.png").stat().st_size > 0
    assert r.summary()["throws"] == 1
    from wambat.bench.sim import campaign_measured  # bench sim --campaign-summary reads it

    measured = campaign_measured(str(tmp_path / "summary.json"))
    assert measured["wall_time_s"] == pytest.approx(r.wall_time)
    assert measured["throws"] == 1 and measured["target"] == "rings"
    (tmp_path / "bad.json").write_text('{"throws": 1}')
    with pytest.raises(InputError, match="bad.json"):
        campaign_measured(str(tmp_path / "bad.json"))


def test_the_rest_rule_is_chosen_and_recorded():
    """`--rest nearest` asks no planner for the rest pose; the summary names the rule."""
    from wambat.cli import build_parser
    from wambat.cli.campaign import REST_RULES as CLI_RULES
    from wambat.sim.closed_loop import REST_RULES

    assert CLI_RULES == REST_RULES
    args = build_parser("campaign").parse_args(["campaign", "--rest", "nearest"])
    assert args.rest == "nearest"
    for name in REST_RULES:
        s = CampaignSettings(EpisodeSettings("pingpong", "board", rest=name), throws=1,
                             seed=2, workers=1)
        result = run_campaign(s, progress=False, planner_factory=StillBatPlanner)
        assert result.summary()["rest"] == name
        assert result.episodes[0].rest["rule"] == name
    with pytest.raises(InputError, match="rest = 'oracle'"):
        EpisodeSettings("pingpong", "board", rest="oracle")
