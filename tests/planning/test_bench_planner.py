"""`wambat bench planner`: its figures are counted from real cycles (small settings here)."""

from __future__ import annotations

import argparse

from wambat.bench import planner as bench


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
