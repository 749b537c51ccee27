"""Bad command-line arguments: refused at the door, naming the option, before any work.

Each case runs `wambat.cli.main(argv)` in-process: it must return 2 (never raise, never print a
traceback) and its stderr must name the offending option (or value). The argument types
themselves are checked property-based (hypothesis): any text either converts to a value
within the documented range or is refused with argparse's error.
"""

from __future__ import annotations

import argparse
import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from wambat.cli import main
from wambat.cli._args import SEED, SEED_MAX, count, real

DEMO = ["demo", "--quiet"]
LIMITS = ["compare-limits", "--quiet", "--joint", "1"]


def _cases(tmp: str) -> list:
    """(argv, words the error must contain): `tmp` is a folder, `{tmp}/file` an existing file."""
    file = f"{tmp}/file"
    return [
        (DEMO + ["--seed", "-1"], "--seed"),
        (DEMO + ["--seed", "1.5"], "--seed"),
        (DEMO + ["--seed", "seven"], "--seed"),
        (DEMO + ["--seed", str(2**40)], "--seed"),
        (DEMO + ["--target-x", "nan"], "--target-x"),
        (DEMO + ["--target-x", "inf"], "--target-x"),
        (DEMO + ["--target-x", "-1e300"], "--target-x"),
        (DEMO + ["--target-x", "two"], "--target-x"),
        (DEMO + ["--target-x", "9.0"], "--target-x = 9.0"),
        (DEMO + ["--target-x", "1.0"], "--target-x = 1.0"),
        (DEMO + ["--out", file], "--out"),
        (DEMO + ["--out", f"{file}/below"], "--out"),
        (DEMO + ["--out", "/proc/wambat-demo"], "--out"),
        (LIMITS + ["--tau", "1e300"], "--tau"),
        (LIMITS + ["--tau", "0"], "--tau"),
        (LIMITS + ["--tau", "-0.3"], "--tau"),
        (LIMITS + ["--tau", "nan"], "--tau"),
        (LIMITS + ["--tau", "inf"], "--tau"),
        (LIMITS + ["--tau", "0.3s"], "--tau"),
        (LIMITS + ["--tau", "0.3", "--start", "0", "nan", "0"], "--start"),
        (LIMITS + ["--tau", "0.3", "--start", "0", "0", "inf"], "--start"),
        (LIMITS + ["--tau", "0.3", "--start", "0", "0"], "--start"),
        (LIMITS + ["--tau", "0.3", "--n-phi", "2"], "--n-phi"),
        (LIMITS + ["--tau", "0.3", "--n-phi", "1000000000"], "--n-phi"),
        (LIMITS + ["--tau", "0.3", "--n-phi", "1e3"], "--n-phi"),
        (LIMITS + ["--tau", "0.3", "--n-grid", "-3"], "--n-grid"),
        (LIMITS + ["--tau", "0.3", "--n-acceleration", "0"], "--n-acceleration"),
        (LIMITS + ["--tau", "0.3", "--plot", f"{tmp}/regions.xyz"], "--plot"),
        (LIMITS + ["--tau", "0.3", "--plot", "/nonexistent-folder/regions.png"], "--plot"),
        (LIMITS + ["--tau", "0.3", "--plot", "/proc/regions.png"], "--plot"),
        (["compare-limits", "--joint", "3", "--tau", "0.3"], "--joint"),
        (["info", "--pose", "nan", "0"], "--pose"),
        (["info", "--pose", "1", "inf"], "--pose"),
        (["info", "--pose", "a", "b"], "--pose"),
        (["info", "--plot", "/nonexistent-folder/arm.png"], "--plot"),
        (["info", "--plot", f"{tmp}/arm.txt"], "--plot"),
        (["info", "--plot", f"{tmp}/dir.png"], "--plot"),
        (["plot", "estimate", "--seed", "-1"], "--seed"),
        (["plot", "estimate", "--frames", "3"], "--frames"),
        (["plot", "estimate", "--frames", "2.5"], "--frames"),
        (["plot", "estimate", "--frames", "1000000000"], "--frames"),
        (["plot", "estimate", "--process-noise", "nan"], "--process-noise"),
        (["plot", "estimate", "--process-noise", "-1"], "--process-noise"),
        (["plot", "estimate", "--out", "/nonexistent-folder/e.png"], "--out"),
        (["plot", "estimate", "--out", f"{tmp}/e.unknown"], "--out"),
        (["plot", "estimate", "--object", "brick"], "--object"),
        (["plot", "coefficients", "--flights", "0"], "--flights"),
        (["plot", "coefficients", "--flights", "1e9"], "--flights"),
        (["plot", "coefficients", "--seed", "-5"], "--seed"),
        (["plot", "coefficients", "--out", f"{file}/c.png"], "--out"),
        (["plot", "process-noise", "--flights", "2"], "--flights"),
        (["plot", "process-noise", "--seed", "x"], "--seed"),
        (["validate-flights", "--outlier-gate", "nan"], "--outlier-gate"),
        (["validate-flights", "--outlier-gate", "-1"], "--outlier-gate"),
        (["validate-flights", "--start", "nan"], "--start"),
        (["validate-flights", "--limit", "1"], "--limit"),
        (["validate-flights", "--limit", "x"], "--limit"),
        (["validate-flights", "--plot", "/nonexistent-folder/v.png"], "--plot"),
        (["validate-flights", "--quiet", f"{tmp}/no-such-dir"], "no-such-dir"),
        (["validate-flights", "--quiet", tmp], "holds no *.hdf5"),
        (["info", "--config", f"{tmp}/missing.toml"], "missing.toml"),
        (["info", "--config", file], f"{file}: joint1.velocty: unknown key"),
        (["no-such-command"], "no-such-command"),
        (["bench", "link", "--rate", "nan"], "--rate"),
        (["arm-server", "--watchdog", "nan"], "--watchdog"),  # the floor: no float option
        (["arm-server", "--duration", "inf"], "--duration"),  # takes nan or inf
        (["arm-server", "--start-pose", "0", "-inf"], "--start-pose"),
        (["bench", "link", "--segments", "0"], "--segments"),
        (["bench", "link", "--realtime", "50"], "--realtime"),
        (["bench", "kinematics", "--min-time", "1e300"], "--min-time"),
        (["bench", "kinematics", "--batch", "-5"], "--batch"),
        (["bench", "trajectory", "--taus", "0.3", "inf"], "--taus"),
        (["bench", "vision", "--batch", "1e9"], "--batch"),
        (["arm-server", "--port", "99999"], "--port"),
        (["arm-server", "--port", "-1"], "--port"),
        (["arm-server", "--watchdog", "0"], "--watchdog"),
        (["arm-server", "--duration", "-1"], "--duration"),
        (["plan", "--state", "1,1,-3,1", "--contact-samples", "1"], "--contact-samples"),
        (["plan", "--state", "1,1,-3,1", "--omega2-samples", "1e9"], "--omega2-samples"),
        (["plan", "--state", "nan,1,-3,1"], "--state"),
        (["plan", "--state", "1,1,-3"], "--state"),
        (["plot", "plan-history", "--seed", "-1", "--out", f"{tmp}/h.png"], "--seed"),
        (["plot", "region", "--contact-samples", "1", "--out", f"{tmp}/r.png"],
         "--contact-samples"),
        (["plot", "region", "--out", f"{tmp}/r.unknown"], "--out"),
        (["campaign", "--throws", "0"], "--throws"),
        (["campaign", "--seed", "-1"], "--seed"),
        (["view", "--episode", tmp], "has no episodes.jsonl"),
        (["preview", "--seed", "-1"], "--seed"),
    ]


N_CASES = len(_cases("/x"))


@pytest.mark.parametrize("index", range(N_CASES))
def test_a_bad_argument_is_refused_naming_the_option(tmp_path, capsys, index):
    (tmp_path / "file").write_text("[arm.joint1]\nvelocty = [-0.5, 0.5]\n")  # also a bad config
    (tmp_path / "dir.png").mkdir()
    argv, words = _cases(str(tmp_path))[index]
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main(argv) == 2, argv
    err = capsys.readouterr().err
    assert words in err, (argv, err)
    assert "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing left behind


def test_demo_with_a_bad_target_creates_no_folder(tmp_path, capsys):
    out = tmp_path / "demo"
    for value in ("nan", "9.0"):
        assert main(["demo", "--quiet", "--out", str(out), "--target-x", value]) == 2
        assert not out.exists()
    assert "--target-x" in capsys.readouterr().err


def test_bench_link_takes_realtime_zero_as_its_help_says():
    """`--realtime 0` is ordinary scheduling (the default), not an error."""
    from wambat.cli import build_parser

    args = build_parser("bench").parse_args(["bench", "link", "--realtime", "0"])
    assert args.realtime == 0


def test_help_and_version_return_zero(capsys):
    assert main(["--version"]) == 0
    assert main(["demo", "--help"]) == 0
    assert "--target-x" in capsys.readouterr().out


# ----------------------------------------------------------------------------- the types


@given(st.text(max_size=12))
def test_real_converts_or_refuses_any_text(text):
    parse = real(0.0, 10.0, lo_open=True, unit="s")
    try:
        x = parse(text)
    except argparse.ArgumentTypeError as err:
        assert repr(text) in str(err)
    else:
        assert math.isfinite(x) and 0.0 < x <= 10.0


@given(st.one_of(st.floats(), st.integers(-10**30, 10**30)))
def test_real_refuses_exactly_the_values_outside_its_range(value):
    parse = real(-1.0, 1.0)
    inside = math.isfinite(value) and -1.0 <= value <= 1.0
    try:
        assert parse(str(value)) == float(value) and inside
    except argparse.ArgumentTypeError:
        assert not inside


@given(st.one_of(st.integers(-2**70, 2**70), st.text(max_size=8)))
def test_seed_converts_or_refuses(value):
    text = str(value)
    try:
        seed = SEED(text)
    except argparse.ArgumentTypeError as err:
        assert repr(text) in str(err)
        assert not (isinstance(value, int) and 0 <= value <= SEED_MAX)
    else:
        assert 0 <= seed <= SEED_MAX and seed == int(text)


def test_count_refuses_floats_written_as_integers():
    parse = count(1, 100)
    for text in ("1.0", "1e2", "nan", "", " ", "0", "101", "True"):
        with pytest.raises(argparse.ArgumentTypeError):
            parse(text)
    assert parse("100") == 100


def test_the_listing_imports_no_command_and_shows_each_ones_help_line():
    """`wambat --help` reads each command's HELP from its source: no command module, nor
    Pinocchio, SciPy or numba, is imported, and every line equals the command's own."""
    import subprocess
    import sys

    from wambat.cli import _command_modules, build_parser

    code = ("import sys; from wambat.cli import main; main(['--help']); "
            "print(sorted(m for m in sys.modules if m.startswith('wambat.cli.') "
            "and not m.startswith('wambat.cli._') or m in ('pinocchio', 'scipy', 'numba')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip().splitlines()[-1] == "[]"
    full = build_parser()
    sub = next(a for a in full._actions if isinstance(a, argparse._SubParsersAction))
    helps = {c.dest: c.help for c in sub._choices_actions}
    assert sorted(helps) == sorted(n.replace("_", "-") for n in _command_modules())
    text = " ".join(out.split())
    for name, line in helps.items():
        assert line and f"{name} {line}" in text, name
