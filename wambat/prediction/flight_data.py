"""Reading the measured ping-pong flights (tests/data/real-ball-flights, see its README).

Each HDF5 file is one flight class (one launcher setting): `originals/<i>/positions` (N, 3) [m],
z up, and `originals/<i>/time_stamps` (N,) [s]. For the planar model of Section 3.1 each flight
is cut before its table bounce (the sample of minimum z; that sample and everything after it
are dropped) and projected onto its own vertical plane: the horizontal direction u is the least
squares line through the (x, y) samples (principal axis), oriented along the motion;
x' = (xy - xy₀)·u is the horizontal distance from the first sample and y' = z.

Time stamps: the recorded stamps jitter by about 0.3 ms rms around a regular frame clock
(period 5.5564 ms, the same in every flight to 1e-5; a frame is missing now and then). At 5 m/s
that jitter is 1.5 mm of apparent position error. `regular_times` replaces the stamps by the
frame clock: frame indices from the stamp differences rounded to whole periods, then the least
squares line stamp = t₀ + P·index. It uses the stamps only (no positions) and falls back to the
raw stamps when the line leaves more than 1 ms rms (a frame count that could not be inferred).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from wambat.errors import InputError
from wambat.paths import TEST_DATA_DIR

__all__ = [
    "DEFAULT_FLIGHT_DIR",
    "FlightClass",
    "MeasuredFlight",
    "load_flight_class",
    "load_flight_classes",
    "planar_projection",
    "pre_bounce_end",
    "regular_times",
]

DEFAULT_FLIGHT_DIR = TEST_DATA_DIR / "real-ball-flights"
MIN_SAMPLES = 20  # a flight with fewer pre-bounce samples is skipped
MAX_CLOCK_RMS = 1e-3  # stamps further than this (rms) from the frame clock are kept as recorded [s]


@dataclass(frozen=True)
class MeasuredFlight:
    """One measured flight before its bounce, in its own vertical plane.

    name: "<file stem>/<index>"; t: (n,) times from the first sample [s]; positions: (n, 2)
    (x', y') [m]; out_of_plane: (n,) horizontal distance from the plane [m]; direction: (2,)
    unit horizontal direction in the world; origin: (3,) first sample in the world [m];
    stamps: (n,) recorded time stamps from the first one [s] (t is either these or the frame
    clock, see `regular_times`); clock_rms: rms of stamps minus the frame clock [s];
    regular: whether t is the frame clock.
    """

    name: str
    t: np.ndarray
    positions: np.ndarray
    out_of_plane: np.ndarray
    direction: np.ndarray
    origin: np.ndarray
    stamps: np.ndarray | None = None
    clock_rms: float = float("nan")
    regular: bool = False


@dataclass(frozen=True)
class FlightClass:
    """The flights of one file (one launcher setting)."""

    name: str
    path: Path
    flights: tuple[MeasuredFlight, ...]
    skipped: tuple[str, ...]


def pre_bounce_end(z: np.ndarray) -> int:
    """Number of samples before the bounce (the index of the minimum of z)."""
    return int(np.argmin(z))


def regular_times(stamps: np.ndarray, max_rms: float = MAX_CLOCK_RMS):
    """The frame clock behind jittered time stamps.

    stamps: (n,) increasing [s]. The nominal period is the median stamp difference; each
    difference is rounded to a whole number (≥ 1) of periods to count frames, and the line
    stamp ≈ t₀ + P·index is fitted by least squares. Returns (times (n,) from the first one [s],
    rms of stamps minus the line [s], ok); when that rms exceeds `max_rms` the frame count is not
    trusted, ok is False and the raw stamps (from the first one) are returned.
    """
    stamps = np.asarray(stamps, dtype=float)
    raw = stamps - stamps[0]
    if stamps.shape[0] < 3:
        return raw, float("nan"), False
    dt = np.diff(stamps)
    index = np.concatenate([[0.0], np.cumsum(np.maximum(1.0, np.round(dt / np.median(dt))))])
    A = np.column_stack([np.ones_like(index), index])
    line = A @ np.linalg.lstsq(A, stamps, rcond=None)[0]
    rms = float(np.sqrt(np.mean((stamps - line) ** 2)))
    if not rms <= max_rms:
        return raw, rms, False
    return line - line[0], rms, True


def planar_projection(positions: np.ndarray):
    """Project (n, 3) world positions onto their vertical plane.

    Returns (n, 2) plane coordinates (x', y' = z), the (n,) signed out-of-plane distances, the
    (2,) unit horizontal direction u (least-squares line through xy, oriented from the first to
    the last sample).
    """
    xy = positions[:, :2]
    centred = xy - xy.mean(axis=0)
    u = np.linalg.svd(centred, full_matrices=False)[2][0]  # principal direction
    if np.dot(xy[-1] - xy[0], u) < 0.0:
        u = -u
    normal = np.array([-u[1], u[0]])
    rel = xy - xy[0]
    plane = np.column_stack([rel @ u, positions[:, 2]])
    return plane, centred @ normal, u


def _read_flight(path: Path, key: str, group) -> tuple[np.ndarray, np.ndarray]:
    """positions (N, 3) [m] and time stamps (N,) [s] of `originals/<key>`, checked.

    InputError naming the file and the flight if a dataset is missing, not numeric, of the
    wrong shape, not finite, or if the stamps do not increase.
    """
    import h5py

    where = f"flight file {str(path)!r}, flight {key!r}"
    if not isinstance(group, h5py.Group):
        raise InputError(f"{where}: 'originals/{key}' is not a group of datasets")
    data = {}
    for name in ("positions", "time_stamps"):
        if name not in group or not isinstance(group[name], h5py.Dataset):
            raise InputError(f"{where}: no dataset {name!r} (it has {sorted(group.keys())})")
        try:
            data[name] = np.asarray(group[name][()], dtype=float)
        except (TypeError, ValueError, OSError) as err:
            raise InputError(f"{where}: dataset {name!r} cannot be read as numbers ({err})") \
                from None
    pos, stamps = data["positions"], data["time_stamps"]
    if pos.ndim != 2 or pos.shape[1] != 3:
        raise InputError(f"{where}: positions have shape {pos.shape}, not (N, 3) (x, y, z)")
    if stamps.shape != (pos.shape[0],):
        raise InputError(f"{where}: time_stamps have shape {stamps.shape}, not "
                         f"({pos.shape[0]},) like the positions")
    for name, values in (("positions", pos), ("time_stamps", stamps)):
        bad = ~np.isfinite(values.reshape(values.shape[0], -1)).all(axis=1)
        if bad.any():
            raise InputError(f"{where}: {int(bad.sum())} sample(s) of {name} are not finite "
                             f"(the first at sample {int(np.argmax(bad))})")
    steps = np.diff(stamps)
    if (steps <= 0.0).any():
        i = int(np.argmax(steps <= 0.0))
        raise InputError(f"{where}: time_stamps must increase; sample {i + 1} "
                         f"({stamps[i + 1]!r} s) does not follow sample {i} ({stamps[i]!r} s)")
    return pos, stamps


def load_flight_class(path: str | Path, limit: int | None = None,
                      regularize_times: bool = False) -> FlightClass:
    """Read one HDF5 file of flights; `limit` keeps only the first flights (by index).

    regularize_times: t is the frame clock of `regular_times` (else the recorded stamps).
    InputError naming the file (and the flight) for a missing, empty, truncated or non-HDF5
    file, a missing group or dataset, a shape other than (N, 3) positions and (N,) stamps,
    non-finite samples and stamps that do not increase. A flight with fewer than MIN_SAMPLES
    samples before its bounce is skipped (named in `skipped`).
    """
    import h5py  # a dependency only of this reader

    path = Path(path)
    if not path.is_file():
        raise InputError(f"flight file {str(path)!r} does not exist")
    if limit is not None and (isinstance(limit, bool) or not isinstance(limit, int) or limit < 1):
        raise InputError(f"limit = {limit!r} must be None or an integer >= 1")
    flights, skipped = [], []
    try:
        h5 = h5py.File(path, "r")
    except OSError as err:
        raise InputError(f"flight file {str(path)!r} is not a readable HDF5 file ({err})") \
            from None
    with h5:
        if "originals" not in h5 or not isinstance(h5["originals"], h5py.Group):
            raise InputError(f"flight file {str(path)!r} has no group 'originals'")
        keys = sorted(h5["originals"].keys(), key=lambda k: (len(k), k))
        if not keys:
            raise InputError(f"flight file {str(path)!r}: group 'originals' holds no flights")
        for key in keys[:limit]:
            pos, stamps = _read_flight(path, key, h5["originals"][key])
            name = f"{path.stem}/{key}"
            n = pre_bounce_end(pos[:, 2])
            if n < MIN_SAMPLES:
                skipped.append(name)
                continue
            pos, stamps = pos[:n], stamps[:n]
            plane, off, u = planar_projection(pos)
            clock, clock_rms, ok = regular_times(stamps)
            regular = bool(regularize_times and ok)
            flights.append(MeasuredFlight(name, clock if regular else stamps - stamps[0], plane,
                                          off, u, pos[0].copy(), stamps - stamps[0], clock_rms,
                                          regular))
    return FlightClass(path.stem, path, tuple(flights), tuple(skipped))


def load_flight_classes(directory: str | Path = DEFAULT_FLIGHT_DIR,
                        limit: int | None = None,
                        regularize_times: bool = False) -> list[FlightClass]:
    """Every `*.hdf5` file of `directory` as a flight class, sorted by name."""
    directory = Path(directory)
    if not directory.is_dir():
        raise InputError(f"directory {str(directory)!r} does not exist or is not a folder")
    files = sorted(directory.glob("*.hdf5"))
    if not files:
        raise InputError(f"directory {str(directory)!r} holds no *.hdf5 flight files")
    return [load_flight_class(f, limit, regularize_times) for f in files]
