"""Tests of wambat.prediction.flight_data (the measured flights) and `wambat validate-flights`."""

from __future__ import annotations

import json

import numpy as np
import pytest

from wambat.cli import main
from wambat.errors import InputError
from wambat.model.flight import simulate_reference
from wambat.prediction.flight_data import (
    DEFAULT_FLIGHT_DIR,
    FlightClass,
    MeasuredFlight,
    load_flight_class,
    load_flight_classes,
    planar_projection,
    pre_bounce_end,
    regular_times,
)
from wambat.prediction.real_flights import validate_class


def test_projection_recovers_a_rotated_vertical_plane():
    """A flight in a vertical plane at 30° (plus a constant offset) projects to its own
    (horizontal distance, height) with zero out-of-plane distance."""
    s = np.linspace(0.0, 2.0, 50)
    z = 1.0 + 0.8 * s - 0.5 * s**2
    u = np.array([np.cos(0.5), np.sin(0.5)])
    pos = np.column_stack([0.2 + s * u[0], -0.1 + s * u[1], z])
    plane, off, direction = planar_projection(pos)
    assert np.allclose(plane, np.column_stack([s, z]), atol=1e-12)
    assert np.max(np.abs(off)) < 1e-12 and np.allclose(direction, u)
    plane_rev, _, dir_rev = planar_projection(pos[::-1])  # oriented along the motion
    assert np.allclose(dir_rev, -u) and plane_rev[-1, 0] == pytest.approx(2.0)


def test_pre_bounce_end_is_the_minimum_of_z():
    assert pre_bounce_end(np.array([1.0, 0.9, 0.77, 0.8, 0.85])) == 2


def test_real_files_are_read_before_the_bounce_in_their_planes():
    """88 flights in 4 classes; each cut before its lowest sample, starting at t = 0, almost
    planar (out-of-plane rms < 5 mm), moving along +x' and falling at the end."""
    classes = load_flight_classes(DEFAULT_FLIGHT_DIR)
    assert {c.name: len(c.flights) for c in classes} == {
        "mn5008_backspin": 15, "mn5008_no_spin": 10, "mn5008_topspin": 15,
        "no_spin_robot_simple": 48}
    for c in classes:
        for f in c.flights:
            assert f.t[0] == 0.0 and np.all(np.diff(f.t) > 0)
            assert np.sqrt(np.mean(f.out_of_plane**2)) < 5e-3
            assert f.positions[-1, 0] > 1.5 and f.positions[-1, 1] < f.positions[-5, 1]


def test_missing_file_and_directory_raise():
    with pytest.raises(InputError, match=r"flight file '/nonexistent.hdf5' does not exist"):
        load_flight_class("/nonexistent.hdf5")
    with pytest.raises(InputError, match=r"directory '/tmp' holds no \*.hdf5 flight files"):
        load_flight_classes("/tmp")


def test_validate_flights_on_a_subset(capsys):
    """The CLI on 3 flights per class: the table has every class and predictor; the accurate
    predictor beats the closed form, which beats gravity only; e_d is near Table 2's 0.1064."""
    assert main(["validate-flights", "--limit", "3", "--json", "--quiet"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [r["class"] for r in out["classes"]] == [
        "mn5008_backspin", "mn5008_no_spin", "mn5008_topspin", "no_spin_robot_simple"]
    for row in out["classes"]:
        med = row["median_error_m"]
        assert row["flights"] == 3 and set(med) == {"closed_form", "rk4", "gravity"}
        assert med["rk4"] < med["closed_form"] < med["gravity"]
        assert med["rk4"] < 0.02 and 0.07 < row["e_d"] < 0.17
        assert row["median_fit_rms_m"] < 3e-3
        # the accurate predictor is the integrated (35): its predictions agree to 20 µm
        assert row["max_rk4_to_reference_integration_m"] < 2e-5
        assert row["median_error_reference_integration_m"] == pytest.approx(med["rk4"], abs=2e-5)


def test_validate_flights_rejects_a_limit_below_two(capsys):
    assert main(["validate-flights", "--limit", "1", "--quiet"]) == 2
    assert "argument --limit: '1' must be an integer in [2, " in capsys.readouterr().err


def test_regular_times_recovers_the_frame_clock_through_jitter_and_missing_frames():
    """Stamps = regular 5.5564 ms clock + 0.3 ms rms jitter, with 5 frames missing: the frame
    clock is recovered to < 0.2 ms (the slope's error over 0.58 s; the raw stamps are off by up
    to ≈ 1 ms), and to < 0.1 ms rms (stamps: 0.3 ms); a stamp series
    whose frame count cannot be inferred (rms > 1 ms from any line) is kept as recorded."""
    rng = np.random.default_rng(42)
    period = 5.5564e-3
    index = np.delete(np.arange(105), [7, 30, 31, 60, 90])
    truth = 3.0 + period * index
    stamps = truth + rng.normal(0.0, 3e-4, truth.shape)
    t, rms, ok = regular_times(stamps)
    assert ok and 2e-4 < rms < 4e-4
    err = t - (truth - truth[0])
    raw_err = (stamps - stamps[0]) - (truth - truth[0])
    assert np.max(np.abs(err)) < 2e-4 < np.max(np.abs(raw_err)) and t[0] == 0.0
    assert np.sqrt(np.mean(err**2)) < 1e-4 < np.sqrt(np.mean(raw_err**2))
    bad = np.cumsum(rng.uniform(1e-3, 1e-2, 100))  # no common period
    t_bad, rms_bad, ok_bad = regular_times(bad)
    assert not ok_bad and rms_bad > 1e-3 and np.array_equal(t_bad, bad - bad[0])


def test_real_flights_keep_their_stamps_and_the_frame_clock_is_regular():
    """Loading with regularize_times: t is the frame clock (equal steps of ≈ 5.556 ms or whole
    multiples) for almost every flight, and the recorded stamps are kept alongside, within
    1 ms of it."""
    cls = load_flight_class(DEFAULT_FLIGHT_DIR / "mn5008_backspin.hdf5", regularize_times=True)
    regular = [f for f in cls.flights if f.regular]
    assert len(regular) >= 14
    for f in regular:
        steps = np.diff(f.t) / 5.5564e-3
        assert np.allclose(steps, np.round(steps), atol=2e-3)
        assert f.clock_rms < 1e-3 and np.sqrt(np.mean((f.t - f.stamps) ** 2)) < 2e-3


def _synthetic_class(outlier: float):
    """Three flights of (35) (e_d = 0.14, e_m·ω = 0.45) sampled at 180 Hz with 1 mm noise;
    the second one with a tracking outlier of `outlier` metres at sample 30."""
    rng = np.random.default_rng(42)
    flights = []
    for i, (speed, angle) in enumerate([(5.2, 0.25), (5.4, 0.27), (5.0, 0.22)]):
        t = np.arange(100) / 180.0
        v0 = speed * np.array([np.cos(angle), np.sin(angle)])
        p, _ = simulate_reference(np.array([0.0, 1.06]), v0, 1.0, 0.14, 0.45, t)
        p = p + rng.normal(0.0, 1e-3, p.shape)
        if i == 1:
            p[30, 1] += outlier
        flights.append(MeasuredFlight(f"syn/{i}", t, p, np.zeros(100), np.array([1.0, 0.0]),
                                      np.zeros(3), stamps=t))
    return FlightClass("syn", DEFAULT_FLIGHT_DIR, tuple(flights), ())


def test_outlier_gate_drops_a_tracking_outlier_and_keeps_the_coefficients():
    """A 50 mm outlier in one of three synthetic flights: the gate drops exactly that sample,
    the own fit of that flight then recovers e_d and e_m·ω within 3 %, and the leave-one-out
    RK4 errors stay at the noise level (< 5 mm); without the gate that flight's own e_m·ω is
    pulled by the outlier (more than 5x further from the truth)."""
    gated = validate_class(_synthetic_class(0.05))
    assert [fp.dropped for fp in gated.per_flight] == [0, 1, 0]
    assert gated.per_flight[1].own_e_d == pytest.approx(0.14, rel=0.03)
    assert gated.per_flight[1].own_k == pytest.approx(0.45, rel=0.03)
    assert gated.worst_error["rk4"] < 5e-3
    assert all(fp.regular_clock for fp in gated.per_flight)
    for fp in gated.per_flight:  # the diagnostic predictions are at the noise level as well
        assert max(fp.own_coefficients_error, fp.own_e_d_error, fp.own_k_error) < 5e-3
    assert 0.0 <= gated.median_error_bootstrap_se <= gated.worst_error["rk4"]
    ungated = validate_class(_synthetic_class(0.05), outlier_gate=None)
    assert ungated.per_flight[1].dropped == 0
    assert (abs(ungated.per_flight[1].own_k - 0.45)
            > 5 * abs(gated.per_flight[1].own_k - 0.45))


def test_validate_class_rejects_an_unknown_clock():
    with pytest.raises(InputError, match=r"clock = 'gps' is not one of \['frame', 'stamps'\]"):
        validate_class(_synthetic_class(0.0), clock="gps")
