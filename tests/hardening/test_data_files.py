"""Bad measured-flight files: small HDF5 files written into tmp_path, one defect each.

Every case must raise InputError naming the file (and the flight, where there is one); the
CLI (`validate-flights DIR`) must exit 2 with that message and no traceback. A NaN inside a
flight must never be taken for the bounce (the minimum of z).
"""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest

from wambat.cli import main
from wambat.errors import InputError
from wambat.prediction.flight_data import load_flight_class, load_flight_classes

N = 60  # samples of a good synthetic flight (the bounce at the last one)


def _flight(n: int = N) -> tuple[np.ndarray, np.ndarray]:
    """A parabola in x, z falling to its lowest point at the last sample; 5.5 ms stamps."""
    t = np.arange(n) * 5.5564e-3
    pos = np.column_stack([3.0 - 4.0 * t, 0.1 * t, 1.0 + 2.0 * t - 9.81 * t**2])
    return pos, 100.0 + t


def _write(path: Path, flights: dict) -> Path:
    with h5py.File(path, "w") as h5:
        group = h5.create_group("originals")
        for key, datasets in flights.items():
            g = group.create_group(key)
            for name, value in datasets.items():
                g.create_dataset(name, data=value)
    return path


def _good(**changes) -> dict:
    pos, stamps = _flight()
    return {"positions": pos, "time_stamps": stamps, **changes}


def _nan_inside() -> dict:
    pos, stamps = _flight()
    pos[20, 2] = np.nan
    return _good(positions=pos)


def _reversed() -> dict:
    pos, stamps = _flight()
    return _good(time_stamps=stamps[::-1].copy())


def _one_step_back() -> dict:
    pos, stamps = _flight()
    stamps[30] = stamps[28]
    return _good(time_stamps=stamps)


CASES = {
    "nan inside the flight": (lambda p: _write(p, {"0": _nan_inside()}), "flight '0'",
                              "not finite (the first at sample 20)"),
    "inf time stamp": (lambda p: _write(p, {"0": _good(time_stamps=np.r_[_flight()[1][:-1],
                                                                          np.inf])}),
                       "flight '0'", "time_stamps are not finite"),
    "two position columns": (lambda p: _write(p, {"0": _good(positions=_flight()[0][:, :2])}),
                             "flight '0'", "not (N, 3)"),
    "positions of one axis": (lambda p: _write(p, {"0": _good(positions=_flight()[0][:, 2])}),
                              "flight '0'", "not (N, 3)"),
    "stamps shorter": (lambda p: _write(p, {"0": _good(time_stamps=_flight()[1][:-5])}),
                       "flight '0'", "like the positions"),
    "stamps of two columns": (lambda p: _write(p, {"0": _good(time_stamps=np.ones((N, 2)))}),
                              "flight '0'", "time_stamps have shape"),
    "constant stamps": (lambda p: _write(p, {"0": _good(time_stamps=np.full(N, 7.0))}),
                        "flight '0'", "must increase"),
    "reversed stamps": (lambda p: _write(p, {"0": _reversed()}), "flight '0'", "must increase"),
    "one stamp repeated": (lambda p: _write(p, {"3": _good(), "4": _one_step_back()}),
                           "flight '4'", "sample 30"),
    "missing positions": (lambda p: _write(p, {"0": {"time_stamps": _flight()[1]}}),
                          "flight '0'", "no dataset 'positions'"),
    "missing stamps": (lambda p: _write(p, {"0": {"positions": _flight()[0]}}),
                       "flight '0'", "no dataset 'time_stamps'"),
    "text positions": (lambda p: _write(p, {"0": _good(positions=np.array([b"a", b"b"]))}),
                       "flight '0'", "cannot be read as numbers"),
    "no originals": (lambda p: h5py.File(p, "w").close() or p, "", "no group 'originals'"),
    "empty originals": (lambda p: _write(p, {}), "", "holds no flights"),
    "empty file": (lambda p: p.write_bytes(b"") and p or p, "", "not a readable HDF5 file"),
    "text file": (lambda p: p.write_text("x,y,z\n1,2,3\n") and p, "", "not a readable HDF5"),
    "truncated": (lambda p: _truncate(_write(p, {"0": _good(), "1": _good()})), "",
                  "not a readable HDF5 file"),
}


def _truncate(path: Path) -> Path:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 3])
    return path


@pytest.mark.parametrize("case", list(CASES))
def test_a_bad_flight_file_is_refused_naming_file_and_flight(tmp_path, case):
    make, flight, words = CASES[case]
    path = make(tmp_path / "flights.hdf5")
    with pytest.raises(InputError) as info:
        load_flight_class(path)
    message = str(info.value)
    assert str(path) in message and flight in message and words in message, message


@pytest.mark.parametrize("case", ["nan inside the flight", "two position columns",
                                  "constant stamps", "reversed stamps", "empty file"])
def test_validate_flights_exits_2_naming_the_file(tmp_path, capsys, case):
    make, flight, words = CASES[case]
    path = make(tmp_path / "flights.hdf5")
    assert main(["validate-flights", str(tmp_path), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and words in err and "Traceback" not in err


def test_a_good_synthetic_file_is_read_and_cut_at_its_bounce(tmp_path):
    path = _write(tmp_path / "good.hdf5", {"0": _good(), "1": _good()})
    fc = load_flight_class(path)
    assert [f.name for f in fc.flights] == ["good/0", "good/1"]
    assert fc.flights[0].t.shape == (N - 1,)  # the lowest sample and after are dropped
    assert np.all(np.isfinite(fc.flights[0].positions))


@pytest.mark.parametrize("limit", [0, -1, 2.5, "3", True])
def test_a_bad_limit_is_named(tmp_path, limit):
    path = _write(tmp_path / "good.hdf5", {"0": _good()})
    with pytest.raises(InputError, match="limit"):
        load_flight_class(path, limit=limit)


def test_a_missing_folder_is_named(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        load_flight_classes(tmp_path / "nowhere")
