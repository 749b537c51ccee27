"""The meshcat server's life, the episode replay and the commands (no browser needed)."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

from tests.viewer.helpers import T_STAR, synthetic_plan, synthetic_scene
from wambat.cli import main
from wambat.errors import InputError, StateError
from wambat.sim.episode import EpisodeSeries
from wambat.viewer.adapters import NoSwing
from wambat.viewer.episode_scene import load_episode, scene_from_episode
from wambat.viewer.view import FRAME_RATE, SwingView


def _gone(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    return False


def test_two_views_at_once_take_their_own_ports_and_leave_no_server(arm):
    scene = synthetic_scene(arm)
    with SwingView(arm, scene) as first, SwingView(arm, scene) as second:
        assert first.url != second.url and first.url.startswith("http://127.0.0.1:")
        pids = (first.server_pid, second.server_pid)
        assert None not in pids and not any(_gone(p) for p in pids)
        page = first.static_html()
        assert len(page) > 500_000 and "MeshCat.Viewer" in page
    assert all(_gone(p) for p in pids)
    with pytest.raises(StateError, match="server is stopped"):
        first.static_html()
    assert FRAME_RATE == 500


def _campaign(tmp_path, arm, index: int = 3, struck: bool = True):
    """A campaign folder with one episode written as the simulator's record and series."""
    plan, incoming = synthetic_plan(arm)
    ticks = np.arange(0.0, 1.0, 0.002)
    ref = np.array(plan.trajectory.sample(ticks)[0])
    ref[ticks < plan.trajectory.t_start] = (0.0, 1.6)
    frames = np.arange(0.0, 0.9, 1 / 142)
    centre = plan.object_at_t_star.position
    pos = np.stack([np.interp(frames, incoming.t, incoming.position[:, k]) for k in range(2)],
                   axis=-1)
    series = EpisodeSeries(tick_t=ticks, arm_angle=ref, arm_velocity=0 * ref, ref_angle=ref,
                           ref_velocity=0 * ref, torque=0 * ref, frame_t=frames,
                           object_position=pos, estimate_position=pos + 1e-3,
                           estimate_velocity=0 * pos)
    state = {"position": centre.tolist(), "velocity": [-5.5, -1.5], "angle": 0.0, "spin": 0.0}
    after = dict(state, velocity=[4.7, 3.9])
    record = {"seed": 11, "index": index, "object": {"name": "pingpong"},
              "target": {"kind": "board", "name": "board", "position": [2.5, 1.0287]},
              "true_coefficients": {"e_d": 0.0, "e_m": 0.0},
              "outcome": {"success": True, "failure_cause": None},
              "impact": {"time": T_STAR, "contact_point": plan.contact_point.tolist(),
                         "normal": plan.normal.tolist(), "object_before": state,
                         "object_after": after},
              "series_file": "series/ep3.json"}
    if not struck:
        record.update(impact=None, outcome={"success": False,
                                            "failure_cause": "no_feasible_state"})
    (tmp_path / "series").mkdir()
    (tmp_path / "series" / "ep3.json").write_text(json.dumps(series.to_dict()))
    (tmp_path / "episodes.jsonl").write_text(json.dumps(record) + "\n")
    return record, series, plan


def test_episode_replay_follows_the_recorded_arm_and_object(tmp_path, arm):
    record, series, plan = _campaign(tmp_path, arm)
    loaded, loaded_series = load_episode(tmp_path, 3)
    assert loaded == record
    scene = scene_from_episode(loaded, loaded_series, arm)
    assert scene.t_star == T_STAR and scene.side == plan.side
    assert scene.t_a == pytest.approx(plan.trajectory.t_start - 0.01, abs=0.002)  # lead 10 ms
    for k in range(2):
        np.testing.assert_allclose(scene.phi[:, k], np.interp(scene.t, series.tick_t,
                                                              series.arm_angle[:, k]), atol=1e-12)
    k = scene.index_at(T_STAR) + 10
    s = scene.t[k] - T_STAR          # drag-free (e_d = e_m = 0): a parabola from the strike
    expect = plan.object_at_t_star.position + s * np.array([4.7, 3.9]) + [0, -4.905 * s * s]
    np.testing.assert_allclose(scene.object_position[k], expect, atol=1e-6)
    with pytest.raises(InputError, match="episode index = 9 is not in"):
        load_episode(tmp_path, 9)


def test_episode_without_a_strike_is_replayed_without_one(tmp_path, arm, capsys):
    _, series, _ = _campaign(tmp_path, arm, struck=False)
    scene = scene_from_episode(*load_episode(tmp_path), arm)
    assert not scene.struck and scene.outgoing is None and scene.contact_point is None
    k = len(scene.t) // 2
    np.testing.assert_allclose(scene.object_position[k], [np.interp(
        scene.t[k], series.frame_t, series.object_position[:, j]) for j in range(2)])
    assert scene.t_end <= series.frame_t[-1] + 0.002
    page = tmp_path / "miss.html"
    assert main(["view", "--episode", str(tmp_path), "--html", str(page), "--json",
                 "--quiet"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["shown"] and out["t_star"] is None and page.is_file()


def test_view_command_writes_the_static_page_and_stops(tmp_path, arm, capsys):
    _campaign(tmp_path, arm)
    page = tmp_path / "ep.html"
    assert main(["view", "--episode", f"{tmp_path}:3", "--html", str(page), "--json",
                 "--quiet"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["shown"] and out["held_s"] == 0.0
    assert out["source"] == "episode 3 (seed 11)" and out["frame_rate"] == 500.0
    assert page.stat().st_size > 500_000


def test_view_command_refuses_a_bad_episode_spec(tmp_path, capsys):
    (tmp_path / "f").write_text("")
    assert main(["view", "--episode", str(tmp_path / "f")]) == 2
    assert "is a file, not a campaign folder" in capsys.readouterr().err
    assert main(["preview", "--html", str(tmp_path / "page.png")]) == 2
    assert "must end in .html" in capsys.readouterr().err


def test_view_refuses_a_folder_without_episodes_before_any_work(tmp_path, capsys):
    """A folder no campaign wrote into is refused naming it (no stand-in scene is shown)."""
    assert main(["view", "--episode", str(tmp_path), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert str(tmp_path) in err and "has no episodes.jsonl" in err and "Traceback" not in err


def test_preview_writes_the_page_of_the_planned_swing(tmp_path, arm, monkeypatch, capsys):
    """The command around the planner's scene (the scene itself: test_scene's planner test):
    the demo's throw without --state, the given state with it."""
    import wambat.viewer.planned_scene as planned

    seen = {}

    def on_demo(demo, settings):
        seen["demo"], seen["settings"] = demo, settings
        return synthetic_scene(arm)

    def on_state(config, state, placed, arm_state):
        seen.update(config=config, state=state, placed=placed, arm_state=arm_state)
        return synthetic_scene(arm)

    monkeypatch.setattr(planned, "scene_from_planner", on_demo)
    monkeypatch.setattr(planned, "scene_from_state", on_state)
    page = tmp_path / "swing.html"
    assert main(["preview", "--seed", "3", "--target-x", "2.2", "--mode", "region",
                 "--html", str(page), "--json", "--quiet"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert (seen["demo"].seed, seen["demo"].target_x, seen["settings"].mode) == (3, 2.2, "region")
    assert out["shown"] and out["t_a"] < out["t_star"] < out["t_end"] and out["held_s"] == 0.0
    assert out["frames"] == round((out["t_end"] - out["t_a"]) / 0.002) + 1
    assert page.stat().st_size > 500_000
    assert main(["preview", "--object", "square", "--state", "2.0,0.1,-5,1,0.3,2", "--t0", "0.2",
                 "--arm-state", "0.1,1.5", "--json", "--quiet", "--hold", "0"]) == 0
    capsys.readouterr()
    assert seen["placed"].target.name == "net" and seen["config"].obj.name == "square"
    np.testing.assert_allclose(seen["config"].target, seen["placed"].point)
    assert (seen["state"].t, seen["state"].theta, seen["state"].omega) == (0.2, 0.3, 2.0)
    np.testing.assert_allclose(seen["arm_state"].angle, [0.1, 1.5])
    assert main(["preview", "--target-x", "9"]) == 2
    assert "--target-x = 9.0 must lie in [1.9377, 3.1577]" in capsys.readouterr().err
    assert main(["preview", "--object", "dumbbell"]) == 2
    assert "give --state for another object" in capsys.readouterr().err


def test_no_swing_is_a_status_not_a_crash(arm, monkeypatch, capsys):
    import wambat.viewer.planned_scene as planned

    monkeypatch.setattr(planned, "scene_from_planner",
                        lambda *a, **k: NoSwing("the planner found no swing: test"))
    assert main(["preview", "--json", "--quiet"]) == 1
    assert json.loads(capsys.readouterr().out) == {"shown": False,
                                                   "reason": "the planner found no swing: test"}


@pytest.mark.parametrize("ci, outcome", [("true", pytest.fail.Exception),
                                         ("", pytest.skip.Exception)])
def test_browser_unavailable_fails_under_ci_and_skips_elsewhere(monkeypatch, ci, outcome):
    from tests.viewer.browser import _unavailable

    monkeypatch.setenv("CI", ci)
    with pytest.raises(outcome, match="no browser here"):
        _unavailable("no browser here")


def test_a_server_that_stops_answering_raises_instead_of_hanging(arm):
    """The view's own server paused (SIGSTOP): the export gives up after the answer timeout;
    a server that exited is named at once."""
    import signal
    import time

    scene = synthetic_scene(arm)
    with SwingView(arm, scene, answer_timeout=1.0) as view:
        pid = view.server_pid
        os.kill(pid, signal.SIGSTOP)
        try:
            start = time.monotonic()
            with pytest.raises(StateError, match="did not answer within 1 s"):
                view.static_html()
            assert time.monotonic() - start < 10.0
        finally:
            os.kill(pid, signal.SIGCONT)
    assert _gone(pid)
    with SwingView(arm, scene) as view:
        os.kill(view.server_pid, signal.SIGTERM)
        view._proc.wait(timeout=10)
        with pytest.raises(StateError, match="exited with status"):
            view.static_html()


def test_a_terminated_view_stops_its_meshcat_server(tmp_path):
    """SIGTERM to a command that is serving (as `timeout` or a session's end sends it) stops
    the meshcat server on the way out, as Ctrl-C does: no orphaned server process remains."""
    import os
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    script = tmp_path / "serve.py"
    script.write_text(
        "from wambat.model.arm import load_arm\n"
        "from tests.viewer.helpers import synthetic_scene\n"
        "from wambat.viewer.session import show\n"
        "arm = load_arm()\n"
        "show(arm, synthetic_scene(arm), hold=60.0)\n")
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2])}
    proc = subprocess.Popen([sys.executable, str(script)], stderr=subprocess.PIPE, text=True,
                            env=env)
    try:
        deadline = time.monotonic() + 90.0
        for line in proc.stderr:  # bounded: the deadline, or the process ends
            if "serving for" in line or time.monotonic() > deadline:
                break
        children = subprocess.run(["pgrep", "-P", str(proc.pid)], capture_output=True,
                                  text=True).stdout.split()
        assert children, "the view's server process was not found"
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=20)
        time.sleep(0.5)
        for pid in map(int, children):
            with pytest.raises(ProcessLookupError):
                os.kill(pid, 0)
    finally:
        if proc.poll() is None:
            proc.kill()
