"""Outputs: folders and figure paths checked before the work, nothing half-written, closed or
full stdout/stderr a clean exit (subprocesses for the real file descriptors)."""

from __future__ import annotations

import errno
import io
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from wambat.cli import main
from wambat.errors import InputError
from wambat.output import (
    Progress,
    atomic_path,
    check_folder,
    check_plot_file,
    save_figure,
    write_text,
)

WAMBAT = [sys.executable, "-m", "wambat.cli"]


class FullStream(io.StringIO):
    """A stream whose writes fail as /dev/full's do."""

    def write(self, text):
        raise OSError(errno.ENOSPC, "No space left on device")


class ClosedStream(io.StringIO):
    def __init__(self):
        super().__init__()
        self.close()


# ----------------------------------------------------------------------------- checks first


@pytest.mark.parametrize("make, words", [
    (lambda t: (t / "f").write_text("x") and t / "f", "is a file, not a folder"),
    (lambda t: (t / "f").write_text("x") and t / "f" / "sub", "is a file, not a folder"),
    (lambda t: Path("/proc/wambat-out"), "is not writable"),
])
def test_bad_output_folders_are_named(tmp_path, make, words):
    path = make(tmp_path)
    with pytest.raises(InputError, match=words) as info:
        check_folder(path, "--out")
    assert "--out" in str(info.value) and str(path) in str(info.value)


def test_a_new_folder_under_a_writable_one_is_accepted_and_not_created(tmp_path):
    assert check_folder(tmp_path / "a" / "b") == tmp_path / "a" / "b"
    assert not (tmp_path / "a").exists()


@pytest.mark.parametrize("name, words", [
    ("plot.xyz", "a format matplotlib writes"), ("plot", "a format matplotlib writes"),
    ("missing/plot.png", "does not exist"), ("dir.png", "is a folder"),
])
def test_bad_plot_paths_are_named(tmp_path, name, words):
    (tmp_path / "dir.png").mkdir()
    with pytest.raises(InputError, match=words) as info:
        check_plot_file(tmp_path / name, "--plot")
    assert str(tmp_path / name) in str(info.value)


@pytest.mark.parametrize("suffix", [".png", ".PNG", ".pdf", ".svg", ".jpg"])
def test_formats_matplotlib_writes_are_accepted(tmp_path, suffix):
    assert check_plot_file(tmp_path / f"a{suffix}") == tmp_path / f"a{suffix}"


# ----------------------------------------------------------------------------- nothing half-written


def test_a_failed_write_leaves_nothing_and_keeps_the_old_file(tmp_path):
    target = tmp_path / "summary.json"
    target.write_text("old")
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("the work failed")
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["summary.json"]
    write_text(target, "new")
    assert target.read_text() == "new" and len(list(tmp_path.iterdir())) == 1


def test_a_figure_that_fails_to_save_leaves_no_file(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure()
    with pytest.raises(ValueError):
        save_figure(fig, tmp_path / "a.png", dpi=-5)  # matplotlib refuses it mid-way
    assert list(tmp_path.iterdir()) == []
    assert save_figure(fig, tmp_path / "a.png").read_bytes()[:4] == b"\x89PNG"
    plt.close(fig)
    assert [p.name for p in tmp_path.iterdir()] == ["a.png"]


# ----------------------------------------------------------------------------- progress


@pytest.mark.parametrize("stream", [FullStream(), ClosedStream()])
def test_progress_on_a_full_or_closed_stream_turns_itself_off(stream):
    bar = Progress("work", total=5, stream=stream, interval=0.0)
    for _ in bar.iterate(range(5)):
        pass
    bar.close()
    assert bar.count == 5 and bar.stream.failed


def test_progress_into_a_file_prints_whole_lines():
    stream = io.StringIO()
    bar = Progress("work", total=3, stream=stream, interval=0.0)
    for _ in range(3):
        bar.update()
    bar.close()
    lines = stream.getvalue().splitlines()
    assert "\r" not in stream.getvalue() and lines and lines[-1].startswith("work: 100%")


def test_progress_with_no_stderr_at_all(monkeypatch):
    monkeypatch.setattr(sys, "stderr", None)
    bar = Progress("work", total=2)
    bar.update(2)
    bar.close()
    assert bar.count == 2


def test_a_full_stdout_in_process_is_exit_1_with_a_message(monkeypatch, capsys):
    monkeypatch.setattr(os, "dup2", lambda *a: None)  # leave pytest's descriptors alone
    monkeypatch.setattr(sys, "stdout", FullStream())
    assert main(["info", "--json"]) == 1
    assert "cannot write the result to stdout: No space left on device" in capsys.readouterr().err


# ----------------------------------------------------------------------------- real descriptors


def _run(shell_redirect: str, *args: str) -> subprocess.CompletedProcess:
    cmd = " ".join([*map(_quote, WAMBAT), *map(_quote, args)]) + " " + shell_redirect
    return subprocess.run(["bash", "-c", cmd], capture_output=True, text=True, timeout=120)


def _quote(s: str) -> str:
    return "'" + s.replace("'", "'\\''") + "'"


@pytest.mark.parametrize("redirect, code, message", [
    (">&-", 1, "stdout is closed"),
    (">/dev/full", 1, "cannot write the result to stdout: No space left on device"),
    (">/dev/full 2>&-", 1, ""),
    ("| head -c 10 >/dev/null", 0, ""),
])
def test_closed_or_full_stdout_is_a_clean_exit(redirect, code, message):
    run = _run(redirect + "; echo rc=$?", "info", "--json")
    assert f"rc={code}" in run.stdout, run
    assert message in run.stderr and "Traceback" not in run.stderr


@pytest.mark.parametrize("redirect", ["2>&-", "2>/dev/full"])
def test_a_closed_or_full_stderr_costs_no_result(tmp_path, redirect):
    """The one-throw demo draws a progress bar on stderr: its result still reaches stdout,
    exit 0."""
    run = _run(redirect, "demo", "--single", "--json", "--out", str(tmp_path / "demo"))
    assert run.returncode == 0, run
    assert json.loads(run.stdout)["perception"]["frames"] > 0
    assert (tmp_path / "demo" / "summary.json").is_file()
