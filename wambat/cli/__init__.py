"""The `wambat` command: a thin layer over the library.

Each module in this package (whose name does not start with `_`) defines
`register(subparsers, common)`, which adds one subcommand whose parser has
`common` among its parents and sets `func` to a function `run(args)` that returns a
JSON-able result, and `HELP`, the subcommand's line in `wambat --help`, a string literal
that the listing reads from the module's source without importing the module. Results are
printed as JSON with `--json`, else as an indented listing (or by the command's own
`formatter`). Progress goes to stderr.
"""

from __future__ import annotations

import argparse
import ast
import importlib
import importlib.util
import os
import pkgutil
import sys
from collections.abc import Sequence

from wambat import __version__
from wambat.cli._args import real
from wambat.config import CONFIG_ENV, check_overrides
from wambat.errors import WambatError
from wambat.output import print_human, print_json, say

__all__ = ["build_parser", "main"]


def _common_options() -> argparse.ArgumentParser:
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--json", action="store_true", help="print the result as JSON")
    common.add_argument("--config", action="append", default=[], metavar="FILE",
                        help="TOML file overriding configuration values (repeatable)")
    common.add_argument("--quiet", action="store_true", help="no progress output on stderr")
    return common


def _command_modules() -> list[str]:
    """The subcommand modules of this package, by name (`arm_server` is `wambat arm-server`)."""
    return sorted(info.name for info in pkgutil.iter_modules(__path__)
                  if not info.name.startswith("_"))


def _help_line(name: str) -> str:
    """The literal `HELP = "..."` of command module `name`, read from its source (no import)."""
    spec = importlib.util.find_spec(f"{__name__}.{name}")
    origin = spec.origin if spec is not None else None
    if origin is None:
        return ""
    with open(origin, encoding="utf-8") as fh:
        tree = ast.parse(fh.read(), origin)
    for node in tree.body:
        if (isinstance(node, ast.Assign) and len(node.targets) == 1
                and isinstance(node.targets[0], ast.Name) and node.targets[0].id == "HELP"
                and isinstance(node.value, ast.Constant) and isinstance(node.value.value, str)):
            return node.value.value
    return ""


def _listing_parser() -> argparse.ArgumentParser:
    """The parser of `wambat`, `wambat --help` and `--version`: every command with its help
    line, no command module imported (a command's own options come with `wambat CMD -h`)."""
    parser = _top_parser()
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in _command_modules():
        subparsers.add_parser(name.replace("_", "-"), help=_help_line(name), add_help=False)
    return parser


def _top_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="wambat", description="Batting an in-flight object to a target with a WAM arm.")
    parser.add_argument("--version", action="version", version=f"wambat {__version__}")
    return parser


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The `wambat` parser; with `command` (as typed, e.g. "arm-server") only that subcommand's
    module is imported, so that one command does not pay for importing every other."""
    parser = _top_parser()
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    common = _common_options()
    names = _command_modules()
    wanted = None if command is None else command.replace("-", "_")
    for name in ([wanted] if wanted in names else names):
        module = importlib.import_module(f"{__name__}.{name}")
        module.register(subparsers, common)
    _finite_floats(parser)
    return parser


def _finite_floats(parser: argparse.ArgumentParser) -> None:
    """Every option still typed plain `float`, in every subcommand, refuses nan and ±inf.

    Commands check their own ranges with the types of `wambat.cli._args`; this is the floor
    for an option that does not (no command means NaN or infinity by a number).
    """
    for action in parser._actions:  # argparse keeps them here; the public API has no accessor
        if isinstance(action, argparse._SubParsersAction):
            for sub in dict.fromkeys(action.choices.values()):
                _finite_floats(sub)
        elif action.type is float:
            action.type = real()


def _say(text: str) -> None:
    """Write one line to stderr if it can still be written (it may be closed or full)."""
    say(text)


def _silence_stdout() -> None:
    """Point file descriptor 1 at /dev/null, so that the flush at exit cannot fail again."""
    try:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    except (AttributeError, OSError, ValueError):
        pass


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command; returns the exit status (0 done, 1 result not delivered, 2 bad input).

    Bad input (a `WambatError`, an argument refused by its type) is reported on stderr as
    `wambat CMD: error: ...` before any work where it can be. A closed or full stdout or
    stderr never gives a traceback: a result that cannot be printed is said on stderr (if it
    is writable) with status 1; a reader that left (`| head`) is not an error.
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help", "--version"):
        parser = _listing_parser()
    else:
        parser = build_parser(argv[0] if not argv[0].startswith("-") else None)
    try:
        args = parser.parse_args(argv)
    except SystemExit as done:  # a refused argument (2, said by argparse), --help, --version
        return done.code if isinstance(done.code, int) else 2
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    prior = os.environ.get(CONFIG_ENV)
    if args.config:
        missing = [p for p in args.config if not os.path.isfile(p)]
        if missing:
            _say(f"wambat {args.command}: error: --config {missing[0]}: no such file")
            return 2
        os.environ[CONFIG_ENV] = os.pathsep.join([p for p in [prior] if p] + args.config)
    try:
        if args.config or prior:  # every override file checked before any work
            check_overrides(())
        result = args.func(args)
    except WambatError as err:
        _say(f"wambat {args.command}: error: {err}")
        return 2
    except KeyboardInterrupt:
        _say(f"wambat {args.command}: interrupted")
        return 130
    finally:  # a command run from Python (tests, notebooks) leaves the environment as it was
        if prior is None:
            os.environ.pop(CONFIG_ENV, None)
        else:
            os.environ[CONFIG_ENV] = prior
    if result is None:
        return 0
    if sys.stdout is None:  # started with stdout closed (`>&-`)
        _say(f"wambat {args.command}: error: stdout is closed: the result was not printed")
        return 1
    try:
        if args.json:
            print_json(result)
        else:
            getattr(args, "formatter", print_human)(result)
        sys.stdout.flush()
    except BrokenPipeError:  # e.g. `wambat info --json | head`: the reader left, not an error
        _silence_stdout()
    except (OSError, ValueError) as err:  # full (`>/dev/full`), closed from inside, ...
        _silence_stdout()
        why = getattr(err, "strerror", None) or err
        _say(f"wambat {args.command}: error: cannot write the result to stdout: {why}")
        return 1
    return int(getattr(args, "exit_code", 0))


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
