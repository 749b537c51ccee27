"""Bad configuration files: every field of every shipped file mutated one at a time.

The cases are generated from the files of `config/`: for each leaf (a number, a string, a list)
a wrong type, NaN, a value beyond any physical range and the key removed; for each table an
unknown key (a misspelling of a real key) and an unknown table. Each case must raise
`ConfigError` whose message names the mutated file and the dotted key. The same mutations as
override files (`[arm.joint1] velocty = ...`), and edited copies of whole files as overrides.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
import tomllib
from hypothesis import given, settings
from hypothesis import strategies as st

from wambat.config import (
    OBJECT_NAMES,
    check_overrides,
    load_arm,
    load_camera,
    load_experiments,
    load_object,
)
from wambat.errors import ConfigError
from wambat.paths import CONFIG_DIR

Loader = Callable[..., Any]
FILES: dict[str, tuple[Path, Loader, tuple[str, ...]]] = {
    "arm": (CONFIG_DIR / "arm.toml", load_arm, ("arm",)),
    "camera": (CONFIG_DIR / "camera.toml", load_camera, ("camera",)),
    "experiments": (CONFIG_DIR / "experiments.toml", load_experiments, ("experiments",)),
    **{name: (CONFIG_DIR / "objects" / f"{name}.toml",
              lambda path=None, overrides=(), n=name: load_object(n, path, overrides),
              ("objects", name)) for name in OBJECT_NAMES},
}


def _leaves(table: dict, prefix: tuple = ()) -> Iterator[tuple[tuple, Any]]:
    for key, value in table.items():
        if isinstance(value, dict):
            yield from _leaves(value, (*prefix, key))
        else:
            yield (*prefix, key), value


def _tables(table: dict, prefix: tuple = ()) -> Iterator[tuple]:
    yield prefix
    for key, value in table.items():
        if isinstance(value, dict):
            yield from _tables(value, (*prefix, key))


def _bad_values(value: Any) -> list[tuple[str, Any]]:
    """(label, bad value) for one shipped leaf value."""
    if isinstance(value, str):
        return [("number for string", 5.0), ("list for string", [value])]
    if isinstance(value, list):
        return [("string in list", ["x"] * len(value)), ("nan in list", [math.nan] * len(value)),
                ("huge in list", [1e300] * len(value)), ("one too many", [*value, value[-1]]),
                ("empty list", []), ("number for list", 1.0)]
    out = [("string for number", "1.0"), ("bool for number", True), ("nan", math.nan),
           ("inf", math.inf), ("huge", 1e300), ("minus huge", -1e300), ("list", [value])]
    if isinstance(value, int):
        out.append(("float for integer", float(value) + 0.5))
    return out


def _toml_string(text: str) -> str:
    """A TOML basic string: backslash, quote and control characters escaped, the rest as is."""
    body = "".join(f"\\u{ord(c):04x}" if ord(c) < 0x20 or ord(c) == 0x7F or c in '"\\' else c
                   for c in text)
    return f'"{body}"'


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return _toml_string(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v == math.inf else
                                            "-inf" if v == -math.inf else repr(v))
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return repr(v)


def _dump(table: dict, prefix: tuple = ()) -> str:
    """A minimal TOML writer for the shapes of the shipped files (tables of leaves)."""
    lines = [f"[{'.'.join(prefix)}]"] if prefix else []
    lines += [f"{k} = {_toml_value(v)}" for k, v in table.items() if not isinstance(v, dict)]
    for k, v in table.items():
        if isinstance(v, dict):
            lines += ["", _dump(v, (*prefix, k))]
    return "\n".join(lines) + "\n"


def _set(table: dict, path: tuple, value: Any) -> None:
    for key in path[:-1]:
        table = table[key]
    table[path[-1]] = value


def _cases() -> Iterator[Any]:
    for kind, (path, _, _) in FILES.items():
        data = tomllib.loads(path.read_text())
        for leaf, value in _leaves(data):
            dotted = ".".join(leaf)
            for label, bad in _bad_values(value):
                yield pytest.param(kind, leaf, bad, dotted, id=f"{kind}:{dotted}:{label}")
            yield pytest.param(kind, leaf, KeyError, dotted, id=f"{kind}:{dotted}:removed")
        for table in _tables(data):
            keys = [k for k, v in _get(data, table).items() if not isinstance(v, dict)]
            # a misspelt key of this table, or an unknown table under it
            bad_key = (keys[0][:-1] + keys[0][-1] * 2) if keys else "zzz"
            under = ".".join(table)
            yield pytest.param(kind, (*table, bad_key), 1.0, bad_key,
                               id=f"{kind}:{under}:unknown key {bad_key}")
            yield pytest.param(kind, (*table, "extra_table"), {"a": 1.0}, "extra_table",
                               id=f"{kind}:{under}:unknown table")


def _get(table: dict, path: tuple) -> dict:
    for key in path:
        table = table[key]
    return table


def _dynamic(kind: str, leaf: tuple) -> bool:
    """Keys whose names are free (a table of named entries): an unknown name is a new entry."""
    return (kind == "arm" and leaf[0] in ("locked", "phi2_ranges") and len(leaf) == 2) or \
        (kind == "experiments" and len(leaf) == 2)


CASES = list(_cases())


@pytest.mark.parametrize("kind, leaf, bad, key", CASES)
def test_a_mutated_shipped_file_is_refused_naming_file_and_key(tmp_path, kind, leaf, bad, key):
    default, load, _ = FILES[kind]
    data = tomllib.loads(default.read_text())
    if _dynamic(kind, leaf) and bad is not KeyError and not isinstance(bad, (list, dict)):
        bad = "not a table"  # a new named entry must at least be a table
    if bad is KeyError:
        del _get(data, leaf[:-1])[leaf[-1]]
    else:
        _set(data, leaf, copy.deepcopy(bad))
    mutated = tmp_path / default.name
    mutated.write_text(_dump(data))
    if _dynamic(kind, leaf) and bad is KeyError:
        # removing a named entry is allowed unless something refers to it
        try:
            load(mutated)
        except ConfigError as err:
            assert str(mutated) in str(err)
        return
    with pytest.raises(ConfigError) as info:
        load(mutated)
    message = str(info.value)
    assert str(mutated) in message
    assert key.split(".")[-1] in message, message


@pytest.mark.parametrize("kind, leaf, bad, key",
                         [c for c in CASES if c.values[2] is not KeyError])
def test_the_same_mutation_in_an_override_file_is_refused(tmp_path, kind, leaf, bad, key):
    _, _, section = FILES[kind]
    if _dynamic(kind, leaf) and not isinstance(bad, (list, dict)):
        bad = "not a table"
    over: dict = {}
    node = over
    for k in (*section, *leaf[:-1]):
        node = node.setdefault(k, {})
    node[leaf[-1]] = copy.deepcopy(bad)
    path = tmp_path / "override.toml"
    path.write_text(_dump(over))
    with pytest.raises(ConfigError) as info:
        check_overrides([path])
    message = str(info.value)
    assert str(path) in message and key.split(".")[-1] in message, message


@pytest.mark.parametrize("kind", list(FILES))
def test_an_edited_copy_of_a_shipped_file_is_applied_and_checked(tmp_path, kind):
    default, load, _ = FILES[kind]
    data = tomllib.loads(default.read_text())
    number = next(leaf for leaf, v in _leaves(data)
                  if isinstance(v, float) and not isinstance(v, bool) and v > 0)
    value = _get(data, number[:-1])[number[-1]]
    _set(data, number, value * 0.999)
    copy_path = tmp_path / f"my_{default.name}"
    copy_path.write_text(_dump(data))
    assert load(overrides=[copy_path]) != load(), f"{number} of the copy was not applied"
    _set(data, number, -5.0e6)
    copy_path.write_text(_dump(data))
    with pytest.raises(ConfigError, match=number[-1]) as info:
        load(overrides=[copy_path])
    assert str(copy_path) in str(info.value)


def test_bat_mass_minus_five_in_a_copy_of_arm_toml_is_refused(tmp_path):
    text = (CONFIG_DIR / "arm.toml").read_text().replace("mass = 0.3433", "mass = -5.0")
    path = tmp_path / "arm_copy.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=r"arm_copy\.toml: bat\.mass: = -5\.0 must lie in"):
        load_arm(overrides=[path])


@pytest.mark.parametrize("text, key, near", [
    ("[arm.joint1]\nvelocty = [-0.5, 0.5]\n", "joint1.velocty", "velocity"),
    ("[arm.jiont1]\nvelocity = [-0.5, 0.5]\n", "jiont1", "joint1"),
    ("[amr]\ncontrol_period = 0.002\n", "amr", "arm"),
    ("[objects.pingpon]\nmass = 0.003\n", "objects.pingpon", "pingpong"),
    ("[camera.lens]\nfocal_lenght = 6e-3\n", "lens.focal_lenght", "focal_length"),
    ("[experiments.targets.board]\nhieght = 0.3\n", "targets.board.hieght", "height"),
])
def test_unknown_keys_are_named_with_the_nearest_known_key(tmp_path, text, key, near):
    path = tmp_path / "typo.toml"
    path.write_text(text)
    with pytest.raises(ConfigError) as info:
        check_overrides([path])
    assert f"{path}: {key}: " in str(info.value) and f"did you mean {near!r}" in str(info.value)


@pytest.mark.parametrize("content", [b"", b"\xff\xfe\x00binary", b"[arm\nx = 1", b"x = = 1"])
def test_unreadable_override_files_are_named(tmp_path, content):
    path = tmp_path / "broken.toml"
    path.write_bytes(content)
    if content == b"":
        check_overrides([path])  # an empty override changes nothing
        return
    with pytest.raises(ConfigError, match="broken.toml"):
        check_overrides([path])


def test_cli_refuses_a_misspelt_config_before_any_work(tmp_path, capsys):
    from wambat.cli import main

    path = tmp_path / "typo.toml"
    path.write_text("[arm.joint1]\nvelocty = [-0.5, 0.5]\n")
    assert main(["info", "--config", str(path)]) == 2
    err = capsys.readouterr().err
    assert "joint1.velocty: unknown key; did you mean 'velocity'?" in err
    assert "Traceback" not in err


@settings(max_examples=80, deadline=None)
@given(st.one_of(st.floats(), st.integers(-10**6, 10**6), st.booleans(), st.text(max_size=5)))
def test_any_restitution_is_applied_or_refused_by_name(tmp_path_factory, value):
    """Property: a value in [0, 1] is applied as given; anything else is refused, named."""
    path = tmp_path_factory.mktemp("prop") / "e.toml"
    path.write_text(f"[objects.pingpong]\nrestitution = {_toml_value(value)}\n")
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    if number and math.isfinite(value) and 0.0 <= value <= 1.0:
        assert load_object("pingpong", overrides=[path]).restitution == float(value)
    else:
        with pytest.raises(ConfigError, match=r"e\.toml: restitution: = "):
            load_object("pingpong", overrides=[path])


def test_a_bad_file_in_wambat_config_is_refused_before_any_work(tmp_path, monkeypatch, capsys):
    from wambat.cli import main

    path = tmp_path / "env.toml"
    path.write_text("[camera]\nfsp = 150.0\n")
    monkeypatch.setenv("WAMBAT_CONFIG", str(path))
    assert main(["info", "--json"]) == 2
    err = capsys.readouterr().err
    assert f"{path}: fsp: unknown key; did you mean 'fps'?" in err and "Traceback" not in err
