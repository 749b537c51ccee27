"""The estimator's chain on measured flights (issue 17), on a few flights of one class.

`validate_class(..., chain=ChainSettings())` feeds each flight's samples up to each plan time
to the HybridEstimator and predicts to the last pre-bounce sample; these tests check the keys
and their consistency, that a flight's chain uses nothing of its own after the plan time, and
the two commands that report it.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from wambat.errors import InputError
from wambat.estimation.real_chain import ChainFlight, ChainSettings, run_chain
from wambat.model.flight import rk4_trajectory
from wambat.paths import TEST_DATA_DIR
from wambat.prediction.flight_data import load_flight_class
from wambat.prediction.real_flights import validate_class

TOPSPIN = TEST_DATA_DIR / "real-ball-flights" / "mn5008_topspin.hdf5"


@pytest.fixture(scope="module")
def report():
    return validate_class(load_flight_class(TOPSPIN, limit=5), predictors=("rk4",),
                          chain=ChainSettings())


def test_chain_reports_every_plan_time_with_consistent_numbers(report):
    """Three plan times; median ≤ worst; no lost track; the calibrated noise model makes the
    mean NIS over the frames up to 0.20 s near 2 (within the pilot's leave-one-out spread:
    1.5-2.6; measured 2.35 on these 5 flights, NIS of accepted frames), and its median R is
    below the paper's 1.11e-5 m² (measured 1.25e-6)."""
    assert [c.t_plan for c in report.chain] == [0.10, 0.15, 0.20]
    for c in report.chain + report.chain_baseline:
        assert c.flights == 5 and c.lost_tracks == 0
        assert 0.0 < c.median_error_m <= c.worst_error_m < 0.1
        assert 0.0 < c.median_error_ideal_m <= c.worst_error_ideal_m
        assert c.nis_band[0] < 2.0 < c.nis_band[1] and c.nees_band[0] < 4.0 < c.nees_band[1]
        assert math.isfinite(c.mean_nees) and c.velocity_sigma_m_s > 0
    last = report.chain[-1]
    assert 1.5 < last.mean_nis < 2.6
    assert 1e-6 < last.measurement_noise_m2 < 1.11e-5
    assert report.chain_baseline[-1].measurement_noise_m2 == 1.11e-5


def test_the_residual_template_removes_the_early_velocity_bias(report):
    """At 0.10 s the uncorrected chain's velocity is below the whole-flight fit (issue 17:
    2-5 cm/s); with the other flights' residual template subtracted the bias is smaller by
    more than half (these 5 topspin flights: measured -3.0 -> -0.23 cm/s)."""
    before, after = report.chain_baseline[0].velocity_bias_m_s, report.chain[0].velocity_bias_m_s
    assert before < -0.02
    assert abs(after) < 0.5 * abs(before)


def test_a_flight_s_chain_uses_none_of_its_samples_after_the_plan_time():
    """Changing a flight's samples after 0.15 s (all but the target) leaves its chain points at
    0.10 and 0.15 s bit for bit (the template and R come from the other flights)."""
    cls = load_flight_class(TOPSPIN, limit=3)
    flights = []
    for f in cls.flights:
        traj = rk4_trajectory([0.0, f.positions[0, 1]], [5.0, 1.0], 1.0, 0.14, -0.3, f.t[-1])
        flights.append(ChainFlight(f.name, f.t, f.positions, 0.14, -0.35, traj, 0.004, 0.01))
    s = ChainSettings(plan_times=(0.10, 0.15))
    _, before = run_chain(flights, s)
    z = flights[0].z.copy()
    late = (flights[0].t > 0.15 + 1e-6) & (np.arange(z.shape[0]) < z.shape[0] - 1)
    z[late] += 0.05
    flights[0] = ChainFlight(flights[0].name, flights[0].t, z, 0.14, -0.35, flights[0].own,
                             0.004, 0.01)
    _, after = run_chain(flights, s)
    assert late.sum() > 10 and after[0] == before[0]


def test_validate_flights_json_has_the_chain_keys(tmp_path, capsys):
    from wambat.cli import main

    (tmp_path / TOPSPIN.name).symlink_to(TOPSPIN)
    assert main(["validate-flights", str(tmp_path), "--limit", "3", "--json", "--quiet"]) == 0
    row = json.loads(capsys.readouterr().out)["classes"][0]
    keys = {"t_plan", "median_error_m", "worst_error_m", "median_error_ideal_m", "mean_nis",
            "converged", "gated_frames", "median_error_crb_floor_m", "worst_error_crb_floor_m",
            "crb_floor_target_fraction", "crb_floor_per_flight"}
    assert [c["t_plan"] for c in row["chain"]] == [0.10, 0.15, 0.20]
    assert all(keys <= set(c) for c in row["chain"] + row["chain_baseline"])
    per = row["chain"][1]["crb_floor_per_flight"]
    assert len(per) == 3 and all(p["rms_m"] >= p["crb_rms_m"] > 0 for p in per)


def test_plot_real_chain_writes_a_png(tmp_path, capsys):
    from wambat.cli import main

    (tmp_path / TOPSPIN.name).symlink_to(TOPSPIN)
    out = tmp_path / "chain.png"
    assert main(["plot", "real-chain", "--directory", str(tmp_path), "--limit", "3",
                 "--plan-times", "0.1", "0.2", "--out", str(out), "--json", "--quiet"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(res["classes"]["mn5008_topspin"]["chain_median_mm"]) == 2


def test_a_class_of_two_flights_reports_why_its_chain_was_not_run():
    """With two flights the leave-one-out prior spread of the online coefficients would come
    from one flight (σ = 0): the chain is not run and the report says why; the ideal-state
    figures are still there (this input was refused with 'e_d_sigma = 0.0 must be > 0')."""
    r = validate_class(load_flight_class(TOPSPIN, limit=2), predictors=("rk4",),
                       chain=ChainSettings())
    assert r.chain == () and r.chain_baseline == ()
    assert "chain not run: 2 flights" in r.chain_note and ">= 3" in r.chain_note
    assert math.isfinite(r.median_error["rk4"])


def test_the_known_coefficients_diagnostic_is_the_chain_with_the_own_coefficients():
    """With online coefficients off and each flight's own e_d, k equal to its class values, the
    known-coefficients figures are the chain's own, bit for bit; with the flights' own
    (hindsight) coefficients on the measured flights they are below the chain's at 0.15 s."""
    cls = load_flight_class(TOPSPIN, limit=3)
    flights = []
    for f in cls.flights:
        traj = rk4_trajectory([0.0, f.positions[0, 1]], [5.0, 1.0], 1.0, 0.14, -0.3, f.t[-1])
        flights.append(ChainFlight(f.name, f.t, f.positions, 0.14, -0.35, traj, 0.004, 0.01,
                                   0.14, -0.35))
    s = ChainSettings(plan_times=(0.10, 0.15), online_coefficients=False)
    for c in run_chain(flights, s)[0]:
        assert c.median_error_known_coefficients_m == c.median_error_m
        assert c.worst_error_known_coefficients_m == c.worst_error_m
        assert c.median_prediction_rms_known_coefficients_m == c.median_prediction_rms_m
    without = [replace(f, own_e_d=math.nan) for f in flights]
    assert math.isnan(run_chain(without, s)[0][0].median_error_known_coefficients_m)


def test_own_coefficients_leave_a_smaller_error_on_the_measured_flights(report):
    """The state part of the floor (issue 17): the chain's filter with each flight's own
    coefficients is closer at 0.15 s than the chain with the class prior (5 topspin flights:
    measured 2.1 against 8.4 mm median)."""
    c = report.chain[1]
    assert c.t_plan == 0.15
    assert c.median_error_known_coefficients_m < c.median_error_m
    for c in report.chain:  # the floor combines both parts flight by flight
        assert c.median_error_floor_m >= max(c.median_error_known_coefficients_m,
                                             c.median_error_ideal_m)
        assert c.worst_error_floor_m >= max(c.worst_error_known_coefficients_m,
                                            c.worst_error_ideal_m)
        assert c.worst_error_floor_m <= math.hypot(c.worst_error_known_coefficients_m,
                                                   c.worst_error_ideal_m)


def test_the_launch_prior_comes_from_the_other_flights_only():
    """ChainSettings(launch_prior=4): the filter starts from the other flights' own-fit launch
    states and coefficients; changing flight 0's own fit leaves its estimates bit for bit (and
    changes flight 1's); fewer than 8 flights are refused."""
    cls = load_flight_class(TOPSPIN, limit=8)
    rng = np.random.default_rng(5)
    flights = []
    for f in cls.flights:
        a = rng.normal(size=6)
        traj = rk4_trajectory([0.002 * a[0], f.positions[0, 1] + 0.002 * a[1]],
                              [5.9 + 0.05 * a[2], 2.2 + 0.05 * a[3]], 1.0, 0.14, -0.3, f.t[-1])
        flights.append(ChainFlight(f.name, f.t, f.positions, 0.14, -0.35, traj, 0.004, 0.01,
                                   0.14 + 0.003 * a[4], -0.35 + 0.01 * a[5]))
    s = ChainSettings(plan_times=(0.10, 0.15), launch_prior=4.0, calibrate_noise=False)
    summary, before = run_chain(flights, s)
    assert all(c.lost_tracks == 0 for c in summary)
    other = rk4_trajectory([0.0, 0.3], [4.0, 2.0], 1.0, 0.1, 0.0, flights[0].t[-1])
    flights[0] = replace(flights[0], own=other, own_e_d=0.2, own_k=0.5)
    _, after = run_chain(flights, s)
    def seen(points):  # what the estimator gave (the ideal and NEES use the own fit itself)
        return [(p.error_m, p.prediction_rms_m, p.nis_sum, p.converged) for p in points]

    assert seen(after[0]) == seen(before[0]) and seen(after[1]) != seen(before[1])
    with pytest.raises(InputError, match="launch_prior with 7 flights"):
        run_chain(flights[:7], s)


def test_the_nis_counts_only_the_frames_the_filter_accepted(report):
    """A sample 5 cm off in every flight is gated (refused) and leaves the chain's mean NIS
    and its calibrated R nearly as they were (the gated frames' NIS, > 18, were counted before
    and raised R for every flight of the class)."""
    flights = list(report.chain_input)
    s = ChainSettings(plan_times=(0.15,))
    clean = run_chain(flights, s)[0][0]
    spoiled = []
    for f in flights:
        z = f.z.copy()
        z[20] += 0.05
        spoiled.append(replace(f, z=z))
    dirty = run_chain(spoiled, s)[0][0]
    assert dirty.gated_frames >= clean.gated_frames + len(flights) - 1
    # measured: NIS 2.48 -> 2.33, R 1.26e-6 -> 1.37e-6 m² (the clipped outliers shift the other
    # flights' noise profile a little); counting the refused frames' NIS (≈ 170 each) would
    # have put the mean NIS near 8
    assert dirty.mean_nis == pytest.approx(clean.mean_nis, rel=0.1)
    assert dirty.measurement_noise_m2 == pytest.approx(clean.measurement_noise_m2, rel=0.15)


@pytest.mark.parametrize("changes, needle", [({"gate_chi2": 0.0}, "gate_chi2"),
                                             ({"launch_prior": -1.0}, "launch_prior")])
def test_bad_chain_settings_are_refused_naming_them(changes, needle):
    with pytest.raises(InputError, match=needle):
        ChainSettings(**changes)



def test_the_cramer_rao_floor_is_reported_per_class_and_flight(report):
    """Per plan time the floor's expected median <= worst, its fraction of draws meeting the
    target a probability, one bound per flight, and the bound shrinking with the plan time
    (5 topspin flights: measured √tr C_T median 12.2 / 7.1 / 5.6 mm, the floor's median
    9.8 / 5.9 / 4.9 mm at 0.10 / 0.15 / 0.20 s)."""
    med = []
    for c in report.chain:
        assert 0.0 < c.median_error_crb_floor_m <= c.worst_error_crb_floor_m < 0.1
        assert 0.0 <= c.crb_floor_target_fraction <= 1.0
        assert [fp.name for fp in c.crb_floor_flights] == [f.name for f in report.chain_input]
        assert c.median_crb_rms_m > 0.0 and c.median_model_error_m > 0.0
        med.append(c.median_crb_rms_m)
    assert med[0] > med[1] > med[2]
