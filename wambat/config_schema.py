"""The schema of the configuration files: pydantic v2 models, strict, unknown keys forbidden.

One model per file of `config/` (`ArmFile`, `CameraFile`, `ObjectFile`, `ExperimentsFile`).
Strict mode: a number where a number is meant (an integer is a number; a string or a boolean is
not), an integer where an integer is meant (`sensor.width = 2048.0` is refused), a table where
a table is meant. Every number is finite and within its physical range (`Num`), every list has
its length (`Numbers`). `check(model, data, path)` validates one table and raises
`ConfigError` naming the file, the dotted key and the value; an unknown key is named with the
nearest known key (difflib) as a suggestion.

Checks across fields (a configuration that `phi2_ranges` lacks, `tau_p` beyond one frame,
geometry keys of the wrong shape) are `cross_checks` of each model, run by `check` after the
fields pass, so that they too are charged to the file that broke them.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Iterator, Sequence
from typing import Annotated, Any, Union, get_args, get_origin

from pydantic import AfterValidator, BaseModel, ConfigDict, ValidationError
from pydantic_core import PydanticCustomError

from wambat.config_names import GEOMETRY_KEYS, OBJECT_NAMES, SHAPES, SIZE_KEYS, TARGET_KINDS
from wambat.errors import ConfigError

__all__ = ["ArmFile", "CameraFile", "ExperimentsFile", "ObjectFile", "Schema", "check",
           "known_keys", "suggest"]

TWO_PI = 2 * math.pi


def _fail(message: str) -> PydanticCustomError:
    return PydanticCustomError("wambat", message.replace("{", "(").replace("}", ")"))


def Range(lo: float = -math.inf, hi: float = math.inf, *, lo_open: bool = False,
          unit: str = "") -> AfterValidator:
    """A float finite and in [lo, hi] ((lo, hi] when lo_open); the unit is quoted in the error."""

    def check_number(x: float) -> float:
        if not math.isfinite(x):
            raise _fail(f"= {x!r} must be finite")
        if x < lo or x > hi or (lo_open and x == lo):
            left = "(" if lo_open else "["
            raise _fail(f"= {x!r} must lie in {left}{lo}, {hi}] {unit}".rstrip())
        return float(x)

    return AfterValidator(check_number)


def IntRange(lo: int, hi: int, unit: str = "") -> AfterValidator:
    """An integer in [lo, hi] (strict: 2048.0 and true are not integers)."""

    def check_int(x: int) -> int:
        if not lo <= x <= hi:
            raise _fail(f"= {x!r} must lie in [{lo}, {hi}] {unit}".rstrip())
        return x

    return AfterValidator(check_int)


def ListOf(n: int | None = None, lo: float = -math.inf, hi: float = math.inf,
           order: str = "", integer: bool = False) -> AfterValidator:
    """A list of `n` (None: one or more) finite numbers in [lo, hi].

    order "<": increasing (for two, an interval (min, max)); "<=": min <= max.
    """

    def check_list(values: list) -> list:
        kind = "integers" if integer else "numbers"
        if n is not None and len(values) != n:
            raise _fail(f"= {values!r} must be a list of {n} {kind}")
        if not values:
            raise _fail(f"= {values!r} must be a list of one or more {kind}")
        if not all(math.isfinite(v) for v in values):
            raise _fail(f"= {values!r} must hold finite numbers")
        if not all(lo <= v <= hi for v in values):
            raise _fail(f"= {values!r}: entries must lie in [{lo}, {hi}]")
        if order and len(values) == 2:
            a, b = values
            if (order == "<" and not a < b) or (order == "<=" and not a <= b):
                raise _fail(f"= [{a}, {b}] must have min {order} max")
        elif order == "<" and not all(values[i] < values[i + 1] for i in range(len(values) - 1)):
            raise _fail(f"= {values!r} must be increasing")
        return values

    return AfterValidator(check_list)


def OneOf(choices: Sequence[str]) -> AfterValidator:
    """A string among `choices`."""

    def check_choice(x: str) -> str:
        if x not in choices:
            raise _fail(f"= {x!r} must be one of {', '.join(map(repr, choices))}")
        return x

    return AfterValidator(check_choice)


Length = Annotated[float, Range(0.0, 10.0, lo_open=True, unit="[m]")]
Mass = Annotated[float, Range(0.0, 100.0, lo_open=True, unit="[kg]")]
Angle = Annotated[float, Range(-TWO_PI, TWO_PI, unit="[rad]")]
AngleRange = Annotated[list[float], ListOf(2, -TWO_PI, TWO_PI, order="<")]


class Schema(BaseModel):
    """Strict, no unknown keys; `cross_checks` yields (dotted key, message) of rules over fields."""

    model_config = ConfigDict(strict=True, extra="forbid")

    def cross_checks(self) -> Iterator[tuple[str, str]]:
        yield from ()


# ----------------------------------------------------------------------------- arm.toml


class Paper(Schema):
    l1: Length
    l2: Length
    l_b: Length
    phi_b: Annotated[float, Range(-math.pi, math.pi, unit="[rad]")]


class Bat(Schema):
    length: Length
    mass: Mass
    width: Length
    thickness: Length
    mount_along: Annotated[float, Range(-2.0, 2.0, unit="[m]")]
    mount_lateral: Annotated[float, Range(-2.0, 2.0, unit="[m]")]


class Joint2(Schema):
    velocity: Annotated[list[float], ListOf(2, -100.0, 100.0, order="<")]
    acceleration: Annotated[list[float], ListOf(2, -1e4, 1e4, order="<")]
    jerk: Annotated[list[float], ListOf(2, -1e7, 1e7, order="<")]
    torque: Annotated[list[float], ListOf(2, -1e4, 1e4, order="<")]


class Joint1(Joint2):
    angle: Annotated[list[float], ListOf(2, -TWO_PI, TWO_PI, order="<")]


class ArmFile(Schema):
    urdf: str
    configuration: str
    control_period: Annotated[float, Range(0.0, 0.1, lo_open=True, unit="[s]")]
    paper: Paper
    locked: dict[str, Angle]
    bat: Bat
    phi2_ranges: dict[str, AngleRange]
    joint1: Joint1
    joint2: Joint2

    def cross_checks(self) -> Iterator[tuple[str, str]]:
        if self.configuration not in self.phi2_ranges:
            names = ", ".join(map(repr, sorted(self.phi2_ranges)))
            yield "configuration", f"= {self.configuration!r} must be one of {names}"


# ----------------------------------------------------------------------------- camera.toml


class Sensor(Schema):
    width: Annotated[int, IntRange(1, 100_000, "[px]")]
    height: Annotated[int, IntRange(1, 100_000, "[px]")]
    pixel_size: Annotated[float, Range(0.0, 1e-3, lo_open=True, unit="[m]")]


class Lens(Schema):
    focal_length: Annotated[float, Range(0.0, 1.0, lo_open=True, unit="[m]")]
    distortion: Annotated[list[float], ListOf(5, -10.0, 10.0)]


class Placement(Schema):
    distance: Length
    center: Annotated[list[float], ListOf(2, -100.0, 100.0)]


class CameraFile(Schema):
    fps: Annotated[float, Range(0.0, 1e5, lo_open=True, unit="[1/s]")]
    tau_p: Annotated[float, Range(0.0, 1.0, lo_open=True, unit="[s]")]
    measurement_noise: Annotated[float, Range(0.0, 1.0, lo_open=True, unit="[m²]")]
    sensor: Sensor
    lens: Lens
    placement: Placement

    def cross_checks(self) -> Iterator[tuple[str, str]]:
        if self.tau_p > 1.0 / self.fps:
            yield "tau_p", (f"= {self.tau_p!r} must lie in (0.0, {1.0 / self.fps}] [s] "
                            "(below one frame period)")


# ----------------------------------------------------------------------------- objects/*.toml


class Geometry(Schema):
    """Every geometry key of every shape; `ObjectFile.cross_checks` keeps the shape's own."""

    diameter: Length | None = None
    ball_diameter: Length | None = None
    ball_mass: Mass | None = None
    rod_length: Length | None = None
    rod_diameter: Length | None = None
    edge: Length | None = None
    thickness: Length | None = None


class ObjectFile(Schema):
    name: str
    shape: Annotated[str, OneOf(SHAPES)]
    mass: Mass
    e_d: Annotated[float, Range(0.0, 10.0, unit="[1/m]")]
    e_m: Annotated[float, Range(-10.0, 10.0)]
    restitution: Annotated[float, Range(0.0, 1.0)]
    friction: Annotated[float, Range(0.0, 10.0)]
    geometry: Geometry

    def cross_checks(self) -> Iterator[tuple[str, str]]:
        yield from _keys_of_kind(self.geometry, GEOMETRY_KEYS[self.shape], "geometry",
                                 f"shape {self.shape!r}")


# ----------------------------------------------------------------------------- experiments


class TargetTable(Schema):
    """Every size key of every kind; `cross_checks` keeps the kind's own."""

    object: Annotated[str, OneOf(OBJECT_NAMES)]
    kind: Annotated[str, OneOf(TARGET_KINDS)]
    y: Annotated[float, Range(-100.0, 100.0, unit="[m]")]
    x_range: Annotated[list[float], ListOf(2, -100.0, 100.0, order="<")] | None = None
    x: Annotated[float, Range(-100.0, 100.0, unit="[m]")] | None = None
    height: Length | None = None
    width: Length | None = None
    spacing: Length | None = None
    opening: Length | None = None
    radii: Annotated[list[float], ListOf(None, 0.0, 10.0, order="<")] | None = None
    paper_success: Annotated[list[int], ListOf(2, 0, 1_000_000, integer=True)]

    def cross_checks(self) -> Iterator[tuple[str, str]]:
        if (self.x_range is None) == (self.x is None):
            yield "x_range", "a target has either x_range = [min, max] or a fixed x, not both"
        yield from _keys_of_kind(self, SIZE_KEYS[self.kind], "", f"kind {self.kind!r}",
                                 among=tuple(k for keys in SIZE_KEYS.values() for k in keys))
        hits, throws = self.paper_success
        if hits > throws:
            yield "paper_success", f"= [{hits}, {throws}]: hits must not exceed throws"


class ExperimentsFile(Schema):
    targets: dict[str, TargetTable]

    def cross_checks(self) -> Iterator[tuple[str, str]]:
        for name, target in self.targets.items():
            for key, message in target.cross_checks():
                yield f"targets.{name}.{key}", message


def _keys_of_kind(table: BaseModel, wanted: Sequence[str], prefix: str, what: str,
                  among: Sequence[str] | None = None) -> Iterator[tuple[str, str]]:
    """(key, message) for each key of `wanted` missing from `table` and each other key set."""
    dotted = f"{prefix}." if prefix else ""
    for key in among if among is not None else type(table).model_fields:
        value = getattr(table, key)
        if key in wanted and value is None:
            yield f"{dotted}{key}", f"missing (a {what} needs {', '.join(wanted)})"
        elif key not in wanted and value is not None:
            yield f"{dotted}{key}", (f"= {value!r} is not a key of {what} "
                                     f"(its keys: {', '.join(wanted)})")


# ----------------------------------------------------------------------------- errors


def _unwrap(tp: Any) -> Any:
    while True:
        origin = get_origin(tp)
        if origin is Annotated:
            tp = get_args(tp)[0]
        elif origin is Union or type(tp).__name__ == "UnionType":
            args = [a for a in get_args(tp) if a is not type(None)]
            tp = args[0] if len(args) == 1 else tp
            if len(args) != 1:
                return tp
        else:
            return tp


def known_keys(model: type[BaseModel], loc: Sequence[str | int]) -> tuple[str, ...]:
    """The keys the schema knows in the table at `loc` (empty if it is not a model's table)."""
    tp: Any = model
    for part in loc:
        tp = _unwrap(tp)
        if isinstance(tp, type) and issubclass(tp, BaseModel):
            if part not in tp.model_fields:
                return ()
            tp = tp.model_fields[str(part)].annotation
        elif get_origin(tp) is dict:
            tp = get_args(tp)[1]
        else:
            return ()
    tp = _unwrap(tp)
    return tuple(tp.model_fields) if isinstance(tp, type) and issubclass(tp, BaseModel) else ()


def suggest(key: str, known: Sequence[str]) -> str:
    """'; did you mean 'x'?' for the nearest known key, or '; known keys: ...'."""
    def closeness(k: str) -> tuple[float, int]:  # ties go to the key of the nearest length
        return difflib.SequenceMatcher(None, key, k).ratio(), -abs(len(k) - len(key))

    best = max(known, key=closeness, default=None)
    if best is not None and closeness(best)[0] >= 0.5:
        return f"; did you mean {best!r}?"
    return f"; known keys: {', '.join(known)}" if known else ""


def dotted(loc: Sequence[str | int]) -> str:
    """('joint1', 'velocity', 0) -> 'joint1.velocity[0]'."""
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "(file)"


_TYPES = {"float_type": "a number", "int_type": "an integer", "string_type": "a string",
          "list_type": "a list", "dict_type": "a table", "model_type": "a table",
          "model_attributes_type": "a table"}


def _message(model: type[BaseModel], error: Any) -> str:
    kind, loc = error["type"], error["loc"]
    if kind == "missing":
        return "missing"
    if kind == "extra_forbidden":
        return f"unknown key{suggest(str(loc[-1]), known_keys(model, loc[:-1]))}"
    if kind == "wambat":
        return str(error["msg"])
    if kind in _TYPES:
        return f"= {error['input']!r} must be {_TYPES[kind]}"
    return f"= {error['input']!r}: {error['msg']}"


def check(model: type[Schema], data: Any, path: object) -> Schema:
    """`data` validated by `model`; ConfigError naming `path`, the first bad key and why."""
    try:
        table = model.model_validate(data)
    except ValidationError as err:
        errors = err.errors(include_url=False)
        first = errors[0]
        others = [dotted(e["loc"]) for e in errors[1:4]]
        more = f" (also: {', '.join(others)}{', ...' if len(errors) > 4 else ''})" if others else ""
        raise ConfigError(path, dotted(first["loc"]), _message(model, first) + more) from None
    for key, message in table.cross_checks():
        raise ConfigError(path, key, message)
    return table
