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
