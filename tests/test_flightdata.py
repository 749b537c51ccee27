"""Tests of wambat.flightdata (the measured flights) and `wambat validate-flights`."""

from __future__ import annotations

import json

import numpy as np
import pytest

from wambat.cli import main
from wambat.errors import InputError
from wambat.flightdata import (
    DEFAULT_FLIGHT_DIR,
    load_flight_class,
    load_flight_classes,
    planar_projection,
    pre_bounce_end,
)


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


def test_validate_flights_rejects_a_limit_below_two(capsys):
    assert main(["validate-flights", "--limit", "1", "--quiet"]) == 2
    assert "--limit = 1 must be >= 2" in capsys.readouterr().err
