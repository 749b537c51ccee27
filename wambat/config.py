"""Configuration: the TOML files of `config/` loaded into validated, frozen dataclasses.

Files: `config/arm.toml` (Fig. 7(b) of the paper and the WAM's limits),
`config/objects/{pingpong,dumbbell,square}.toml` (Fig. 4(a) and Table 2),
`config/camera.toml` (Section 8, Appendices D and G), `config/experiments.toml`
(the targets of Section 8).

Any value can be overridden by user files (`--config my.toml` on the command line,
which sets `WAMBAT_CONFIG` for every loader; `overrides=[...]` in Python):
an override file holds tables named after the file they change — `[arm]`,
`[arm.joint1]`, `[camera.lens]`, `[objects.pingpong]`, `[experiments.targets.board]` —
and is merged key by key over the defaults. Every loader validates on construction:
a missing key, a value outside its physical range or a non-finite value raises
`ConfigError` naming the file, the key and the value.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

import tomllib

from wambat.errors import ConfigError
from wambat.paths import CONFIG_DIR, REPO_ROOT

__all__ = [
    "CONFIG_ENV",
    "GRAVITY",
    "OBJECT_NAMES",
    "ArmConfig",
    "BatConfig",
    "CameraConfig",
    "ExperimentsConfig",
    "JointLimits",
    "ObjectConfig",
    "PaperArm",
    "Target",
    "environment_overrides",
    "load_arm",
    "load_camera",
    "load_experiments",
    "load_object",
]

GRAVITY = 9.81  # [m/s²]
CONFIG_ENV = "WAMBAT_CONFIG"  # override files for every loader, set by `wambat --config`
OBJECT_NAMES = ("pingpong", "dumbbell", "square")
SHAPES = ("ball", "dumbbell", "square")
TARGET_KINDS = ("board", "pins", "net", "rings")


# ----------------------------------------------------------------------------- reading


def _read_toml(path: Path) -> dict:
    path = Path(path)
    if not path.is_file():
        raise ConfigError(path, "(file)", "no such configuration file")
    try:
        with path.open("rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as err:
        raise ConfigError(path, "(file)", f"not valid TOML: {err}") from err


def _merge(base: dict, over: Mapping) -> dict:
    out = dict(base)
    for k, v in over.items():
        out[k] = _merge(out[k], v) if isinstance(v, Mapping) and isinstance(out.get(k), dict) else v
    return out


def environment_overrides() -> tuple[Path, ...]:
    """Override files named in `WAMBAT_CONFIG` (separated by the OS path separator).

    The `wambat` command sets it from `--config`, so that every loader called by a
    command, however deep, sees the user's files. Explicit `overrides=` come after it.
    """
    value = os.environ.get(CONFIG_ENV, "")
    return tuple(Path(p) for p in value.split(os.pathsep) if p)


def _load(default: Path, section: Sequence[str],
          overrides: Sequence[Path | str]) -> tuple[dict, str]:
    """The default file merged with the `section` tables of each override file.

    Override files are those of `WAMBAT_CONFIG`, then `overrides`. Returns the merged
    table and a description of the sources for error messages.
    """
    data = _read_toml(default)
    sources = [str(default)]
    for path in (*environment_overrides(), *overrides):
        table: Any = _read_toml(Path(path))
        for name in section:
            table = table.get(name, {}) if isinstance(table, Mapping) else {}
        if table:
            data = _merge(data, table)
            sources.append(str(path))
    return data, " + ".join(sources)


class _Reader:
    """Typed access to one table, raising ConfigError with the file and dotted key."""

    def __init__(self, source: str, table: Mapping, prefix: str = ""):
        self.source, self.table, self.prefix = source, table, prefix

    def _key(self, key: str) -> str:
        return f"{self.prefix}{key}"

    def _get(self, key: str) -> Any:
        if key not in self.table:
            raise ConfigError(self.source, self._key(key), "missing")
        return self.table[key]

    def sub(self, key: str) -> _Reader:
        value = self._get(key)
        if not isinstance(value, Mapping):
            raise ConfigError(self.source, self._key(key), f"= {value!r} must be a table")
        return _Reader(self.source, value, f"{self._key(key)}.")

    def has(self, key: str) -> bool:
        return key in self.table

    def number(self, key: str, lo: float = -math.inf, hi: float = math.inf,
               lo_open: bool = False, unit: str = "") -> float:
        value = self._get(key)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(self.source, self._key(key), f"= {value!r} must be a number")
        x = float(value)
        if not math.isfinite(x):
            raise ConfigError(self.source, self._key(key), f"= {x!r} must be finite")
        if x < lo or x > hi or (lo_open and x == lo):
            left = "(" if lo_open else "["
            raise ConfigError(self.source, self._key(key),
                              f"= {x!r} must lie in {left}{lo}, {hi}] {unit}".rstrip())
        return x

    def string(self, key: str, choices: Sequence[str] | None = None) -> str:
        value = self._get(key)
        if not isinstance(value, str):
            raise ConfigError(self.source, self._key(key), f"= {value!r} must be a string")
        if choices is not None and value not in choices:
            raise ConfigError(self.source, self._key(key),
                              f"= {value!r} must be one of {', '.join(map(repr, choices))}")
        return value

    def numbers(self, key: str, n: int | None = None, lo: float = -math.inf,
                hi: float = math.inf) -> tuple[float, ...]:
        value = self._get(key)
        if not isinstance(value, (list, tuple)) or (n is not None and len(value) != n):
            want = f"a list of {n} numbers" if n else "a list of numbers"
            raise ConfigError(self.source, self._key(key), f"= {value!r} must be {want}")
        out = []
        for v in value:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ConfigError(self.source, self._key(key),
                                  f"= {value!r} must hold finite numbers")
            if not lo <= v <= hi:
                raise ConfigError(self.source, self._key(key),
                                  f"= {value!r}: entries must lie in [{lo}, {hi}]")
            out.append(float(v))
        return tuple(out)

    def interval(self, key: str, lo: float = -math.inf, hi: float = math.inf,
                 strict: bool = True) -> tuple[float, float]:
        a, b = self.numbers(key, 2, lo, hi)
        if (strict and not a < b) or (not strict and not a <= b):
            rel = "<" if strict else "<="
            raise ConfigError(self.source, self._key(key), f"= [{a}, {b}] must have min {rel} max")
        return a, b


def _freeze(d: Mapping) -> Mapping:
    return MappingProxyType(dict(d))


# ----------------------------------------------------------------------------- arm


@dataclass(frozen=True)
class JointLimits:
    """Ranges of one joint, each (min, max)."""

    angle: tuple[float, float]         # Φ [rad]
    velocity: tuple[float, float]      # Ω [rad/s]
    acceleration: tuple[float, float]  # Ψ [rad/s²]
    jerk: tuple[float, float]          # [rad/s³]
    torque: tuple[float, float]        # [N·m]


@dataclass(frozen=True)
class PaperArm:
    """The planar arm's figures as printed in Fig. 7(b), used as checks."""

    l1: float     # [m]
    l2: float     # [m]
    l_b: float    # [m]
    phi_b: float  # [rad]


@dataclass(frozen=True)
class BatConfig:
    length: float         # [m]
    mass: float           # [kg]
    width: float          # [m] normal to the work plane
    thickness: float      # [m]
    mount_along: float    # [m] from the elbow along the forearm
    mount_lateral: float  # [m]


@dataclass(frozen=True)
class ArmConfig:
    urdf: Path
    configuration: str
    control_period: float                 # [s]
    paper: PaperArm
    locked: Mapping[str, float]           # WAM joint name -> angle [rad]
    bat: BatConfig
    phi2_ranges: Mapping[str, tuple[float, float]]
    joints: tuple[JointLimits, JointLimits]  # paper's J1 (WAM j2), J2 (WAM j4)
    source: str = ""


_LENGTH = dict(lo=0.0, hi=10.0, lo_open=True, unit="[m]")
_MASS = dict(lo=0.0, hi=100.0, lo_open=True, unit="[kg]")


def _joint(r: _Reader, angle: tuple[float, float]) -> JointLimits:
    return JointLimits(
        angle=angle,
        velocity=r.interval("velocity", -100.0, 100.0),
        acceleration=r.interval("acceleration", -1e4, 1e4),
        jerk=r.interval("jerk", -1e7, 1e7),
        torque=r.interval("torque", -1e4, 1e4),
    )


def load_arm(path: Path | str | None = None, overrides: Sequence[Path | str] = ()) -> ArmConfig:
    """Load `config/arm.toml` (or `path`), with override files' `[arm]` tables merged in."""
    data, source = _load(Path(path) if path else CONFIG_DIR / "arm.toml", ["arm"], overrides)
    r = _Reader(source, data)
    urdf = Path(r.string("urdf"))
    urdf = urdf if urdf.is_absolute() else REPO_ROOT / urdf
    p, b, lk = r.sub("paper"), r.sub("bat"), r.sub("locked")
    ranges_r = r.sub("phi2_ranges")
    phi2 = {k: ranges_r.interval(k, -2 * math.pi, 2 * math.pi) for k in ranges_r.table}
    configuration = r.string("configuration", sorted(phi2))
    locked = {k: lk.number(k, -2 * math.pi, 2 * math.pi) for k in lk.table}
    j1 = r.sub("joint1")
    joints = (_joint(j1, j1.interval("angle", -2 * math.pi, 2 * math.pi)),
              _joint(r.sub("joint2"), phi2[configuration]))
    return ArmConfig(
        urdf=urdf,
        configuration=configuration,
        control_period=r.number("control_period", 0.0, 0.1, lo_open=True, unit="[s]"),
        paper=PaperArm(l1=p.number("l1", **_LENGTH), l2=p.number("l2", **_LENGTH),
                       l_b=p.number("l_b", **_LENGTH), phi_b=p.number("phi_b", -math.pi, math.pi)),
        locked=_freeze(locked),
        bat=BatConfig(length=b.number("length", **_LENGTH), mass=b.number("mass", **_MASS),
                      width=b.number("width", **_LENGTH),
                      thickness=b.number("thickness", **_LENGTH),
                      mount_along=b.number("mount_along", -2.0, 2.0),
                      mount_lateral=b.number("mount_lateral", -2.0, 2.0)),
        phi2_ranges=_freeze(phi2),
        joints=joints,
        source=source,
    )


# ----------------------------------------------------------------------------- objects


@dataclass(frozen=True)
class ObjectConfig:
    """A flying object: geometry, mass, and the coefficients of Table 2."""

    name: str
    shape: str                     # "ball" | "dumbbell" | "square"
    mass: float                    # [kg]
    geometry: Mapping[str, float]  # [m] (and [kg] for dumbbell ball_mass)
    moment_of_inertia: float       # σ_o about the axis normal to Π [kg m²], derived
    e_d: float                     # drag constant of eq. (35) [1/m]
    e_m: float                     # lift constant of eq. (35) [-]
    restitution: float             # energetic coefficient e
    friction: float                # μ
    source: str = ""


_GEOMETRY_KEYS = {
    "ball": ("diameter",),
    "dumbbell": ("ball_diameter", "ball_mass", "rod_length", "rod_diameter"),
    "square": ("edge", "thickness"),
}


def load_object(name: str, path: Path | str | None = None,
                overrides: Sequence[Path | str] = ()) -> ObjectConfig:
    """Load `config/objects/<name>.toml` (or `path`), with `[objects.<name>]` overrides."""
    from wambat.model.objects import moment_of_inertia  # geometry lives with the shapes

    if path is None:
        if name not in OBJECT_NAMES:
            raise ConfigError(CONFIG_DIR / "objects", "name",
                              f"= {name!r} must be one of {', '.join(map(repr, OBJECT_NAMES))}")
        path = CONFIG_DIR / "objects" / f"{name}.toml"
    data, source = _load(Path(path), ["objects", name], overrides)
    r = _Reader(source, data)
    shape = r.string("shape", SHAPES)
    g = r.sub("geometry")
    geometry = {k: g.number(k, 0.0, 10.0, lo_open=True) for k in _GEOMETRY_KEYS[shape]}
    mass = r.number("mass", **_MASS)
    try:
        sigma = moment_of_inertia(shape, geometry, mass)
    except ValueError as err:
        raise ConfigError(source, "geometry", str(err)) from err
    return ObjectConfig(
        name=r.string("name"), shape=shape, mass=mass, geometry=_freeze(geometry),
        moment_of_inertia=sigma,
        e_d=r.number("e_d", 0.0, 10.0, unit="[1/m]"), e_m=r.number("e_m", -10.0, 10.0),
        restitution=r.number("restitution", 0.0, 1.0), friction=r.number("friction", 0.0, 10.0),
        source=source,
    )


# ----------------------------------------------------------------------------- camera


@dataclass(frozen=True)
class CameraConfig:
    fps: float                      # [1/s]
    tau_p: float                    # [s]
    measurement_noise: float        # R [m²] per coordinate
    width: int                      # [px]
    height: int                     # [px]
    pixel_size: float               # [m]
    focal_length: float             # [m]
    distortion: tuple[float, ...]   # OpenCV (k1, k2, p1, p2, k3)
    distance: float                 # [m]
    center: tuple[float, float]     # [m]
    source: str = ""

    @property
    def frame_period(self) -> float:
        """Time between two frames [s]."""
        return 1.0 / self.fps


def load_camera(path: Path | str | None = None,
                overrides: Sequence[Path | str] = ()) -> CameraConfig:
    """Load `config/camera.toml` (or `path`), with `[camera]` overrides."""
    data, source = _load(Path(path) if path else CONFIG_DIR / "camera.toml", ["camera"], overrides)
    r = _Reader(source, data)
    fps = r.number("fps", 0.0, 1e5, lo_open=True, unit="[1/s]")
    tau_p = r.number("tau_p", 0.0, 1.0 / fps, lo_open=True, unit="[s] (below one frame period)")
    noise = r.number("measurement_noise", 0.0, 1.0, lo_open=True, unit="[m²]")
    s, lens, pl = r.sub("sensor"), r.sub("lens"), r.sub("placement")
    return CameraConfig(
        fps=fps,
        tau_p=tau_p,
        measurement_noise=noise,
        width=int(s.number("width", 1, 1e5)), height=int(s.number("height", 1, 1e5)),
        pixel_size=s.number("pixel_size", 0.0, 1e-3, lo_open=True, unit="[m]"),
        focal_length=lens.number("focal_length", 0.0, 1.0, lo_open=True, unit="[m]"),
        distortion=lens.numbers("distortion", 5, -10.0, 10.0),
        distance=pl.number("distance", **_LENGTH),
        center=pl.numbers("center", 2, -100.0, 100.0),  # type: ignore[arg-type]
        source=source,
    )


# ----------------------------------------------------------------------------- experiments


@dataclass(frozen=True)
class Target:
    """One experiment's target: where it stands and how big it is."""

    name: str
    kind: str                        # "board" | "pins" | "net" | "rings"
    object: str                      # the object batted to it
    y: float                         # [m] height of its reference point
    x_range: tuple[float, float]     # [m] where it may be placed along x
    size: Mapping[str, Any]          # kind-specific dimensions [m]
    paper_success: tuple[int, int]   # (hits, throws) in the paper


_SIZE_KEYS = {"board": ("height", "width"), "pins": ("height", "width", "spacing"),
              "net": ("opening",), "rings": ("radii",)}


@dataclass(frozen=True)
class ExperimentsConfig:
    targets: Mapping[str, Target]
    source: str = ""


def load_experiments(path: Path | str | None = None,
                     overrides: Sequence[Path | str] = ()) -> ExperimentsConfig:
    """Load `config/experiments.toml` (or `path`), with `[experiments]` overrides."""
    data, source = _load(Path(path) if path else CONFIG_DIR / "experiments.toml",
                         ["experiments"], overrides)
    r = _Reader(source, data).sub("targets")
    targets = {}
    for name in r.table:
        t = r.sub(name)
        kind = t.string("kind", TARGET_KINDS)
        x_range = t.interval("x_range", -100, 100) if t.has("x_range") else (t.number("x"),) * 2
        size = {k: (t.numbers(k, lo=0.0, hi=10.0) if k == "radii" else t.number(k, **_LENGTH))
                for k in _SIZE_KEYS[kind]}
        hits, throws = t.numbers("paper_success", 2, 0, 1e6)
        if hits > throws:
            raise ConfigError(source, f"targets.{name}.paper_success",
                              f"= [{hits}, {throws}]: hits must not exceed throws")
        targets[name] = Target(name=name, kind=kind, object=t.string("object", OBJECT_NAMES),
                               y=t.number("y", -100, 100), x_range=x_range, size=_freeze(size),
                               paper_success=(int(hits), int(throws)))
    return ExperimentsConfig(targets=_freeze(targets), source=source)
