"""Reading the measured ping-pong flights (tests/data/real-ball-flights, see its README).

Each HDF5 file is one flight class (one launcher setting): `originals/<i>/positions` (N, 3) [m],
z up, and `originals/<i>/time_stamps` (N,) [s]. For the planar model of Section 3.1 each flight
is cut before its table bounce (the sample of minimum z; that sample and everything after it
are dropped) and projected onto its own vertical plane: the horizontal direction u is the least
squares line through the (x, y) samples (principal axis), oriented along the motion;
x' = (xy - xy₀)·u is the horizontal distance from the first sample and y' = z.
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
]

DEFAULT_FLIGHT_DIR = TEST_DATA_DIR / "real-ball-flights"
MIN_SAMPLES = 20  # a flight with fewer pre-bounce samples is skipped


@dataclass(frozen=True)
class MeasuredFlight:
    """One measured flight before its bounce, in its own vertical plane.

    name: "<file stem>/<index>"; t: (n,) times from the first sample [s]; positions: (n, 2)
    (x', y') [m]; out_of_plane: (n,) horizontal distance from the plane [m]; direction: (2,)
    unit horizontal direction in the world; origin: (3,) first sample in the world [m].
    """

    name: str
    t: np.ndarray
    positions: np.ndarray
    out_of_plane: np.ndarray
    direction: np.ndarray
    origin: np.ndarray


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


def load_flight_class(path: str | Path, limit: int | None = None) -> FlightClass:
    """Read one HDF5 file of flights; `limit` keeps only the first flights (by index)."""
    import h5py  # a dependency only of this reader

    path = Path(path)
    if not path.is_file():
        raise InputError(f"flight file {str(path)!r} does not exist")
    flights, skipped = [], []
    with h5py.File(path, "r") as h5:
        if "originals" not in h5:
            raise InputError(f"flight file {str(path)!r} has no group 'originals'")
        keys = sorted(h5["originals"].keys(), key=lambda k: (len(k), k))
        for key in keys[:limit]:
            group = h5["originals"][key]
            pos = np.asarray(group["positions"], dtype=float)
            stamps = np.asarray(group["time_stamps"], dtype=float)
            name = f"{path.stem}/{key}"
            n = pre_bounce_end(pos[:, 2])
            if n < MIN_SAMPLES or not np.all(np.isfinite(pos[:n])):
                skipped.append(name)
                continue
            pos, stamps = pos[:n], stamps[:n]
            plane, off, u = planar_projection(pos)
            flights.append(MeasuredFlight(name, stamps - stamps[0], plane, off, u, pos[0].copy()))
    return FlightClass(path.stem, path, tuple(flights), tuple(skipped))


def load_flight_classes(directory: str | Path = DEFAULT_FLIGHT_DIR,
                        limit: int | None = None) -> list[FlightClass]:
    """Every `*.hdf5` file of `directory` as a flight class, sorted by name."""
    directory = Path(directory)
    files = sorted(directory.glob("*.hdf5"))
    if not files:
        raise InputError(f"directory {str(directory)!r} holds no *.hdf5 flight files")
    return [load_flight_class(f, limit) for f in files]
