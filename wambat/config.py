"""Configuration: the TOML files of `config/` loaded into validated, frozen dataclasses.

Files: `config/arm.toml` (Fig. 7(b) of the paper and the WAM's limits),
`config/objects/{pingpong,dumbbell,square}.toml` (Fig. 4(a) and Table 2),
`config/camera.toml` (Section 8, Appendices D and G), `config/experiments.toml`
(the targets of Section 8).

Any value can be overridden by user files (`--config my.toml` on the command line,
which sets `WAMBAT_CONFIG` for every loader; `overrides=[...]` in Python):
an override file holds tables named after the file they change — `[arm]`,
`[arm.joint1]`, `[camera.lens]`, `[objects.pingpong]`, `[experiments.targets.board]` —
and is merged key by key over the defaults; an edited copy of one file of `config/` is an
override file too (its keys say which file it changes). Every loader validates against the
schema of `wambat.config_schema` (pydantic, strict, unknown keys forbidden): the default file
on its own, then again after each override file, so that a missing or unknown key (with the
nearest known one suggested), a value of the wrong type, outside its physical range or not
finite raises `ConfigError` naming the file that brought it, the key and the value.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import tomllib

from wambat.config_names import GEOMETRY_KEYS, OBJECT_NAMES, SHAPES, SIZE_KEYS, TARGET_KINDS
from wambat.errors import ConfigError
from wambat.paths import CONFIG_DIR, REPO_ROOT

if TYPE_CHECKING:  # the schema (pydantic) is imported by the first load, not by `wambat --help`
    from wambat.config_schema import Joint2, Schema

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
    "SHAPES",
    "TARGET_KINDS",
    "Target",
    "check_overrides",
    "environment_overrides",
    "load_arm",
    "load_camera",
    "load_experiments",
    "load_object",
]

GRAVITY = 9.81  # [m/s²]
CONFIG_ENV = "WAMBAT_CONFIG"  # override files for every loader, set by `wambat --config`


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
    except UnicodeDecodeError as err:
        raise ConfigError(path, "(file)", f"not valid TOML (not UTF-8 text: {err})") from err
    except OSError as err:
        raise ConfigError(path, "(file)", f"cannot be read: {err.strerror or err}") from err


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


_SECTIONS = ("arm", "camera", "objects", "experiments")


def _file_models() -> dict[str, type[Schema]]:
    from wambat import config_schema as cs

    return {"arm": cs.ArmFile, "camera": cs.CameraFile, "objects": cs.ObjectFile,
            "experiments": cs.ExperimentsFile}


def _override_tables(path: Path, data: dict, names: Sequence[str]) -> dict:
    """The override file `data` as {section: table} ({"objects": {name: table}} for objects).

    A file either holds tables named after the files it changes (`[arm]`, `[camera]`,
    `[objects.<name>]`, `[experiments]`), or is an edited copy of one file of `config/`
    (its top-level keys are that file's; an object file's copy is the object its `name`
    says). Anything else raises ConfigError naming the key, with the nearest known one.
    `names`: object names an `[objects]` table may hold.
    """
    from wambat.config_schema import suggest

    if all(k in _SECTIONS for k in data):
        tables = dict(data)
    else:
        copies = [s for s, m in _file_models().items() if all(k in m.model_fields for k in data)]
        if not copies:
            key = next(k for k in data if k not in _SECTIONS)
            raise ConfigError(path, key, "unknown section" + suggest(key, _SECTIONS)
                              + " (an override file holds [arm], [camera], [objects.NAME] or "
                              "[experiments] tables, or is a copy of one file of config/)")
        section = copies[0]
        if section == "objects":
            name = data.get("name")
            if not isinstance(name, str) or name not in names:
                raise ConfigError(path, "name", f"= {name!r}: a copy of an object file must "
                                  f"name its object, one of {', '.join(map(repr, names))}")
            tables = {"objects": {name: data}}
        else:
            tables = {section: data}
    for section, table in tables.items():
        if not isinstance(table, Mapping):
            raise ConfigError(path, section, f"= {table!r} must be a table")
    for name, table in tables.get("objects", {}).items():
        if name not in names:
            raise ConfigError(path, f"objects.{name}", "unknown object" + suggest(name, names))
        if not isinstance(table, Mapping):
            raise ConfigError(path, f"objects.{name}", f"= {table!r} must be a table")
    return tables


def _load(default: Path, section: Sequence[str], overrides: Sequence[Path | str],
          kind: str) -> tuple[Any, str]:
    """The default file merged with the `section` tables of each override file, validated.

    Override files are those of `WAMBAT_CONFIG`, then `overrides`. The default file is checked
    against `model` on its own, then again after each override file is merged in, so that an
    error names the file that brought it. Returns the validated model and a description of
    the sources. `kind`: "arm", "camera", "objects" or "experiments" (the model).
    """
    from wambat.config_schema import check

    model = _file_models()[kind]
    data = _read_toml(default)
    table = check(model, data, default)
    sources = [str(default)]
    names = tuple(dict.fromkeys((*OBJECT_NAMES, *section[1:])))
    for path in (*environment_overrides(), *overrides):
        over: Any = _override_tables(Path(path), _read_toml(Path(path)), names)
        for name in section:
            over = over.get(name, {})
        if over:
            data = _merge(data, over)
            table = check(model, data, path)
            sources.append(str(path))
    return table, " + ".join(sources)


def check_overrides(overrides: Sequence[Path | str]) -> None:
    """Load every configuration with `overrides` (and `WAMBAT_CONFIG`): ConfigError if bad.

    The `wambat` command calls it on its `--config` files before any work, so that a key a
    command does not read is still checked.
    """
    load_arm(overrides=overrides)
    load_camera(overrides=overrides)
    load_experiments(overrides=overrides)
    for name in OBJECT_NAMES:
        load_object(name, overrides=overrides)


def _freeze(d: Mapping) -> Mapping:
    return MappingProxyType(dict(d))


def _pair(values: Sequence[float]) -> tuple[float, float]:
    return float(values[0]), float(values[1])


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


def _joint(j: Joint2, angle: tuple[float, float]) -> JointLimits:
    return JointLimits(angle=angle, velocity=_pair(j.velocity),
                       acceleration=_pair(j.acceleration), jerk=_pair(j.jerk),
                       torque=_pair(j.torque))


def load_arm(path: Path | str | None = None, overrides: Sequence[Path | str] = ()) -> ArmConfig:
    """Load `config/arm.toml` (or `path`), with override files' `[arm]` tables merged in."""
    f, source = _load(Path(path) if path else CONFIG_DIR / "arm.toml", ["arm"], overrides,
                      "arm")
    urdf = Path(f.urdf)
    urdf = urdf if urdf.is_absolute() else REPO_ROOT / urdf
    phi2 = {k: _pair(v) for k, v in f.phi2_ranges.items()}
    p, b = f.paper, f.bat
    return ArmConfig(
        urdf=urdf,
        configuration=f.configuration,
        control_period=f.control_period,
        paper=PaperArm(l1=p.l1, l2=p.l2, l_b=p.l_b, phi_b=p.phi_b),
        locked=_freeze(f.locked),
        bat=BatConfig(length=b.length, mass=b.mass, width=b.width, thickness=b.thickness,
                      mount_along=b.mount_along, mount_lateral=b.mount_lateral),
        phi2_ranges=_freeze(phi2),
        joints=(_joint(f.joint1, _pair(f.joint1.angle)), _joint(f.joint2, phi2[f.configuration])),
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


def load_object(name: str, path: Path | str | None = None,
                overrides: Sequence[Path | str] = ()) -> ObjectConfig:
    """Load `config/objects/<name>.toml` (or `path`), with `[objects.<name>]` overrides."""
    from wambat.model.objects import moment_of_inertia  # geometry lives with the shapes

    if path is None:
        if name not in OBJECT_NAMES:
            raise ConfigError(CONFIG_DIR / "objects", "name",
                              f"= {name!r} must be one of {', '.join(map(repr, OBJECT_NAMES))}")
        path = CONFIG_DIR / "objects" / f"{name}.toml"
    f, source = _load(Path(path), ["objects", name], overrides, "objects")
    geometry = {k: getattr(f.geometry, k) for k in GEOMETRY_KEYS[f.shape]}
    try:
        sigma = moment_of_inertia(f.shape, geometry, f.mass)
    except ValueError as err:
        raise ConfigError(source, "geometry", str(err)) from err
    return ObjectConfig(
        name=f.name, shape=f.shape, mass=f.mass, geometry=_freeze(geometry),
        moment_of_inertia=sigma, e_d=f.e_d, e_m=f.e_m, restitution=f.restitution,
        friction=f.friction, source=source,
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
    f, source = _load(Path(path) if path else CONFIG_DIR / "camera.toml", ["camera"], overrides,
                      "camera")
    return CameraConfig(
        fps=f.fps, tau_p=f.tau_p, measurement_noise=f.measurement_noise,
        width=f.sensor.width, height=f.sensor.height, pixel_size=f.sensor.pixel_size,
        focal_length=f.lens.focal_length, distortion=tuple(f.lens.distortion),
        distance=f.placement.distance, center=_pair(f.placement.center), source=source,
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


@dataclass(frozen=True)
class ExperimentsConfig:
    targets: Mapping[str, Target]
    source: str = ""


def load_experiments(path: Path | str | None = None,
                     overrides: Sequence[Path | str] = ()) -> ExperimentsConfig:
    """Load `config/experiments.toml` (or `path`), with `[experiments]` overrides."""
    f, source = _load(Path(path) if path else CONFIG_DIR / "experiments.toml",
                      ["experiments"], overrides, "experiments")
    targets = {}
    for name, t in f.targets.items():
        x_range = _pair(t.x_range) if t.x_range is not None else (float(t.x),) * 2
        size = {k: (tuple(getattr(t, k)) if k == "radii" else getattr(t, k))
                for k in SIZE_KEYS[t.kind]}
        targets[name] = Target(name=name, kind=t.kind, object=t.object, y=t.y, x_range=x_range,
                               size=_freeze(size),
                               paper_success=(t.paper_success[0], t.paper_success[1]))
    return ExperimentsConfig(targets=_freeze(targets), source=source)
