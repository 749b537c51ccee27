"""Configuration loading: the shipped files load with the paper's values; bad values are named."""

from __future__ import annotations

import math

import pytest

from wambat.config import (
    OBJECT_NAMES,
    load_arm,
    load_camera,
    load_experiments,
    load_object,
)
from wambat.errors import ConfigError, InputError


def test_arm_has_the_paper_ranges_of_fig_7b():
    arm = load_arm()
    j1, j2 = arm.joints
    assert j1.angle == (-0.429, 3.571) and j1.velocity == (-1.6, 1.6)
    assert j1.acceleration == (-8.0, 8.0)
    assert j2.angle == (-0.9, 3.1) and j2.velocity == (-5.0, 5.0)
    assert j2.acceleration == (-60.0, 60.0)
    assert arm.phi2_ranges == {"a": (-0.9, 3.1), "b": (-3.1, 0.9)}
    paper = (arm.paper.l1, arm.paper.l2, arm.paper.l_b, arm.paper.phi_b)
    assert paper == (0.5518, 0.4075, 0.21, 0.1107)
    assert arm.urdf.name == "wam4_bat.urdf" and arm.urdf.is_absolute()
    assert dict(arm.locked) == {"wam_j1": 0.0, "wam_j3": 0.0}


def test_phi1_range_is_wam_j2_shifted_by_half_pi():
    lo, hi = load_arm().joints[0].angle
    assert lo == pytest.approx(-2.0 + math.pi / 2, abs=1e-3)
    assert hi == pytest.approx(2.0 + math.pi / 2, abs=1e-3)


def test_second_starting_configuration_selects_mirrored_phi2(tmp_path):
    over = tmp_path / "b.toml"
    over.write_text('[arm]\nconfiguration = "b"\n')
    assert load_arm(overrides=[over]).joints[1].angle == (-3.1, 0.9)


@pytest.mark.parametrize(
    "name, table",
    [("pingpong", (0.0027, 0.1064, 0.0149, 0.70, 0.60)),
     ("dumbbell", (0.0188, 0.0738, 0.0016, 0.50, 0.60)),
     ("square", (0.0282, 0.0353, 0.0002, 0.39, 0.55))],
)
def test_objects_carry_table_2(name, table):
    o = load_object(name)
    assert (o.mass, o.e_d, o.e_m, o.restitution, o.friction) == table


def test_moments_of_inertia_follow_the_geometry():
    ball = load_object("pingpong")
    assert ball.moment_of_inertia == pytest.approx(2 / 3 * 0.0027 * 0.02**2, rel=1e-12)
    square = load_object("square")
    assert square.moment_of_inertia == pytest.approx(0.0282 * 0.07**2 / 6, rel=1e-12)
    dumbbell = load_object("dumbbell")
    # Balls at ±(0.053 + sqrt(0.02² − 0.015358²)) = ±0.06581 dominate:
    # 2 · 0.0027 · 0.06581² ≈ 2.34e-5.
    balls_only = 2 * 0.0027 * (0.053 + math.sqrt(0.02**2 - 0.015358**2)) ** 2
    assert balls_only < dumbbell.moment_of_inertia < 2 * balls_only
    assert all(load_object(n).moment_of_inertia > 0 for n in OBJECT_NAMES)


def test_camera_matches_the_paper():
    cam = load_camera()
    assert (cam.fps, cam.tau_p, cam.measurement_noise) == (142.0, 3.25e-3, 1.11e-5)
    assert (cam.width, cam.height) == (2048, 1088)
    assert cam.frame_period == pytest.approx(1 / 142)


def test_experiment_targets_of_section_8():
    t = load_experiments().targets
    assert set(t) == {"board", "pins", "net", "rings"}
    assert t["board"].y == 1.0287 and t["board"].x_range == (1.9377, 3.1577)
    assert t["pins"].object == "dumbbell" and t["pins"].size["spacing"] == 0.045
    assert t["rings"].x_range == (2.8321, 2.8321) and t["rings"].size["radii"] == (0.1, 0.2, 0.3)
    hits, throws = t["board"].paper_success
    assert round(100 * hits / throws, 1) == 50.0


def test_override_changes_one_value_and_keeps_the_rest(tmp_path):
    over = tmp_path / "mine.toml"
    over.write_text("[objects.pingpong]\ne_d = 0.12\n[camera.lens]\nfocal_length = 8e-3\n")
    o = load_object("pingpong", overrides=[over])
    assert o.e_d == 0.12 and o.e_m == 0.0149
    cam = load_camera(overrides=[over])
    assert cam.focal_length == 8e-3 and cam.fps == 142.0


@pytest.mark.parametrize(
    "text, key, words",
    [("[objects.pingpong]\nrestitution = 1.2\n", "restitution", "= 1.2 must lie in [0.0, 1.0]"),
     ("[objects.pingpong]\nmass = -1\n", "mass", "= -1.0 must lie in (0.0, 100.0]"),
     ("[objects.pingpong]\ne_d = nan\n", "e_d", "= nan must be finite"),
     ("[objects.pingpong]\nshape = 'cube'\n", "shape", "must be one of"),
     ("[objects.pingpong.geometry]\ndiameter = 'big'\n", "geometry.diameter", "must be a number")],
)
def test_bad_object_values_name_file_key_and_value(tmp_path, text, key, words):
    over = tmp_path / "bad.toml"
    over.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_object("pingpong", overrides=[over])
    msg = str(info.value)
    assert str(over) in msg and f": {key}: " in msg and words in msg
    assert isinstance(info.value, (InputError, ValueError))


def test_bad_arm_values_are_named(tmp_path):
    over = tmp_path / "bad.toml"
    over.write_text("[arm.joint1]\nvelocity = [1.6, -1.6]\n")
    rule = r"joint1\.velocity: = \[1\.6, -1\.6\] must have min < max"
    with pytest.raises(ConfigError, match=rule):
        load_arm(overrides=[over])
    over.write_text('[arm]\nconfiguration = "c"\n')
    with pytest.raises(ConfigError, match=r"configuration: = 'c' must be one of 'a', 'b'"):
        load_arm(overrides=[over])


def test_missing_key_and_missing_file_are_named(tmp_path):
    bad = tmp_path / "cam.toml"
    bad.write_text("fps = 142.0\n")
    with pytest.raises(ConfigError, match=r"cam\.toml: tau_p: missing"):
        load_camera(bad)
    with pytest.raises(ConfigError, match=r"nope\.toml: \(file\): no such configuration file"):
        load_arm(tmp_path / "nope.toml")
    with pytest.raises(ConfigError, match=r"name: = 'brick' must be one of"):
        load_object("brick")


def test_tau_p_must_fit_in_one_frame(tmp_path):
    over = tmp_path / "slow.toml"
    over.write_text("[camera]\ntau_p = 0.01\n")
    with pytest.raises(ConfigError, match=r"tau_p: = 0\.01 must lie in \(0\.0, 0\.00704"):
        load_camera(overrides=[over])


def test_environment_overrides_reach_every_loader(tmp_path, monkeypatch):
    over = tmp_path / "env.toml"
    over.write_text("[arm.joint1]\nvelocity = [-1.0, 1.0]\n[camera]\nfps = 150.0\n")
    monkeypatch.setenv("WAMBAT_CONFIG", str(over))
    assert load_arm().joints[0].velocity == (-1.0, 1.0)
    assert load_camera().fps == 150.0


def test_cli_config_flag_changes_the_derived_model(tmp_path, capsys):
    """--config reaches the loaders deep inside a command: a turned base turns the plane."""
    import json

    from wambat.cli import main

    assert main(["info", "--json"]) == 0
    default = json.loads(capsys.readouterr().out)["arm"]["plane"]["x_world"]
    over = tmp_path / "turned.toml"
    over.write_text("[arm.locked]\nwam_j1 = 0.5\n")
    assert main(["info", "--json", "--config", str(over)]) == 0
    turned = json.loads(capsys.readouterr().out)["arm"]["plane"]["x_world"]
    assert default == pytest.approx([-1.0, 0.0, 0.0], abs=1e-12)
    assert turned == pytest.approx([-math.cos(0.5), -math.sin(0.5), 0.0], abs=1e-9)
    assert main(["info", "--config", str(tmp_path / "missing.toml")]) == 2
    assert "missing.toml: no such file" in capsys.readouterr().err
