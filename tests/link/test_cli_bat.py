"""`wambat bat` and the link options of `arm-server` and `campaign`: bad arguments refused at
the door (exit status 2, the option named), before any throw runs."""

from __future__ import annotations

import pytest

from wambat.cli import main


@pytest.mark.parametrize(("argv", "words"), [
    (["bat", "--arm", "http://127.0.0.1:5016"], "tcp://127.0.0.1:PORT"),
    (["bat", "--arm", "tcp://127.0.0.1:0"], "tcp://127.0.0.1:PORT"),
    (["bat", "--arm", "tcp://127.0.0.1:5016", "--direct"], "--direct"),
    (["bat", "--arm", "tcp://127.0.0.1:5016", "--key-env", "WAMBAT_NO_SUCH_KEY"], "no link key"),
    (["bat", "--object", "dumbbell", "--target", "board"], "--target 'board'"),
    (["bat", "--throw", "-1"], "--throw"),
    (["arm-server", "--clock", "simulated", "--backend", "wam"], "--backend 'wam'"),
    (["arm-server", "--clock", "sundial"], "--clock"),
    (["campaign", "--arm", "tcp://127.0.0.1:5016", "--scheduler", "tcp://127.0.0.1:8786"],
     "--scheduler"),
])
def test_bad_link_arguments_are_refused(argv, words, capsys, monkeypatch):
    monkeypatch.delenv("WAMBAT_LINK_KEY", raising=False)
    assert main(argv + ["--quiet"]) == 2
    assert words in capsys.readouterr().err


def test_bat_over_the_link_prints_the_in_process_episode(arm, tmp_path, capsys):
    """`wambat bat --arm tcp://...` against a server the test starts (simulated clock) prints
    the same episode as `wambat bat` with the arm side in process."""
    import json

    from tests.link.helpers import KEY
    from wambat.link.server import ArmServer
    from wambat.sim.link_backend import SimulatedWam

    key_file = tmp_path / "key"
    key_file.write_bytes(KEY + b"\n")
    throw = ["bat", "--seed", "0", "--throw", "4", "--json", "--quiet"]
    assert main(throw) == 0
    local = json.loads(capsys.readouterr().out)
    with ArmServer(arm, SimulatedWam(arm), KEY, clock="simulated") as server:
        host, port = server.address
        assert main(throw + ["--arm", f"tcp://{host}:{port}", "--key-file", str(key_file)]) == 0
        ticks = server.stats.ticks
    remote = json.loads(capsys.readouterr().out)
    assert local["arm"] == "link, arm side in process" and remote["arm"].startswith("link, arm")
    assert remote["episode"] == local["episode"] and remote["episode"]["plans"] > 0
    assert ticks > 0 and remote["refused_by_arm"] == local["refused_by_arm"]
