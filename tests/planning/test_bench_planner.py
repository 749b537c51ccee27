"""`wambat bench planner`: its figures are counted from real cycles (small settings here)."""

from __future__ import annotations

import argparse

import numpy as np

from wambat.bench import planner as bench
from wambat.sim.closed_loop import REPLAN_MARGIN


def test_bench_reports_percentiles_plans_and_areas_per_object():
    parser = argparse.ArgumentParser()
    bench.add_arguments(parser)
    # the bench's own 50 × 50 (since the stop constraint, bfa10d7, the ball's flights have
    # no stoppable state at 12-30 samples per axis)
    args = parser.parse_args(["--flights", "1", "--cycles", "2", "--modes", "region",
                              "--contact-samples", "50",
                              "--omega2-samples", "50"])
    out = bench.run(args, progress_enabled=False)
    region = out["modes"]["region"]
    assert region["cycles"] == 2 * len(bench.SCENARIOS)
    assert region["p50_ms"] <= region["p95_ms"] <= region["p99_ms"] <= region["max_ms"]
    assert region["cpu"]["cycles"] == region["cycles"]
    assert set(region["objects"]) == {"pingpong", "dumbbell", "square"}
    assert region["fraction_with_plan"] == 1.0 and region["mean_region_area"] > 0
    assert region["meets_target"] == (region["p95_ms"] <= bench.TARGETS_MS["region"])
    # each flight's first cycle is cold, the others warm; together they are all cycles
    assert region["cpu_cold"]["cycles"] == len(bench.SCENARIOS)
    assert region["cpu_warm"]["cycles"] == len(bench.SCENARIOS)
    # every cycle planned: no NoPlan times; each tried at least one t*, at most max_tries
    assert region["cpu_no_plan"] == {}
    tried = region["t_star_tried"]
    assert 1.0 <= tried["mean"] <= tried["max"] <= 7
    assert 0 <= tried["cycles_over_one"] <= region["cycles"]


def test_flight_sampling_plans_until_the_loop_stops_replanning():
    """--sampling flight: every frame from --start until the running t* is within
    REPLAN_MARGIN of t0 + τ_p (as the closed loop), one cold cycle per flight."""
    from wambat.config import load_camera, load_object
    from wambat.model.arm import load_arm
    from wambat.planning import Plan, Planner, PlannerConfig, PlannerSettings

    name, (target, x, point, omega) = "dumbbell", bench.SCENARIOS["dumbbell"]
    obj = load_object(name)
    settings = PlannerSettings(mode="region", contact_samples=50, omega2_samples=50)
    pl = Planner(PlannerConfig.load(name, target, x, settings=settings, arm=load_arm()))
    period = load_camera().frame_period
    t0s = 0.2 + period * np.arange(int((bench.FLIGHT_TIME + bench.FLIGHT_TAIL - 0.2) / period))
    out = bench._flight_cycles(pl, obj, *bench._throw(obj, point, omega), omega, t0s,
                               whole=True)
    n = len(out)
    assert 40 <= n < t0s.size
    plans = [r for _, _, r in out if isinstance(r, Plan)]
    t_end = plans[-1].trajectory.t_end              # the running plan after the last cycle
    assert t0s[n] + pl.config.tau_p > t_end - REPLAN_MARGIN
    before = [r for _, _, r in out[:-1] if isinstance(r, Plan)][-1].trajectory.t_end
    assert t0s[n - 1] + pl.config.tau_p <= before - REPLAN_MARGIN
    frames = bench._flight_cycles(pl, obj, *bench._throw(obj, point, omega), omega, t0s[:10])
    assert len(frames) == 10                        # the default sampling: --cycles frames


def test_warmup_cycles_run_unmeasured_before_the_first_flight(monkeypatch):
    calls = []
    real = bench._flight_cycles

    def counted(planner, obj, p0, v0, omega, t0s, *args, **kw):
        calls.append(len(t0s))
        return real(planner, obj, p0, v0, omega, t0s, *args, **kw)

    monkeypatch.setattr(bench, "_flight_cycles", counted)
    parser = argparse.ArgumentParser()
    bench.add_arguments(parser)
    args = parser.parse_args(["--flights", "1", "--cycles", "3", "--modes", "paper",
                              "--warmup-cycles", "2"])
    out = bench.run(args, progress_enabled=False)
    assert calls == [2, 3, 3, 3]          # the warm-up's 2 frames, then 3 per flight
    assert out["modes"]["paper"]["cycles"] == 9 and out["settings"]["warmup_cycles"] == 2


def test_t_star_tried_counts_the_cycles_that_tried_more_than_one():
    assert bench._tries([1, 1, 3, 7]) == {"mean": 3.0, "max": 7, "cycles_over_one": 2}
    assert bench._tries([]) == {}
