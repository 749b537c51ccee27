"""Argument types that check a value at the door: argparse calls them while it parses.

Each returns the converted value or raises `argparse.ArgumentTypeError`, which argparse turns
into `wambat CMD: error: argument --OPTION: <why>` and exit status 2, before any work starts
(so a bad `--target-x` costs no computation and leaves no folder behind).

    p.add_argument("--seed", type=SEED)
    p.add_argument("--tau", type=real(0.0, 60.0, lo_open=True, unit="s"))
    p.add_argument("--plot", type=plot_file)
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from pathlib import Path

from wambat.errors import InputError
from wambat.output import check_folder, check_plot_file

__all__ = ["SEED", "SEED_MAX", "count", "out_folder", "plot_file", "real"]

SEED_MAX = 2**32 - 1  # numpy's legacy generators take seeds in [0, 2³² − 1]


def real(lo: float = -math.inf, hi: float = math.inf, *, lo_open: bool = False,
         unit: str = "") -> Callable[[str], float]:
    """A finite float in [lo, hi] ((lo, hi] when lo_open); `unit` is quoted in the error."""
    left = "(" if lo_open else "["
    where = f" in {left}{lo:g}, {hi:g}]" if (lo, hi) != (-math.inf, math.inf) else ""
    rule = f"a finite number{where}" + (f" [{unit}]" if unit else "")

    def parse(text: str) -> float:
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        if not math.isfinite(x) or x < lo or x > hi or (lo_open and x == lo):
            raise argparse.ArgumentTypeError(f"{text!r} must be {rule}")
        return x

    parse.__name__ = "number"
    return parse


def count(lo: int, hi: int) -> Callable[[str], int]:
    """An integer in [lo, hi] (written as an integer: "3.0" and "1e3" are refused)."""

    def parse(text: str) -> int:
        try:
            n = int(text, 10)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if not lo <= n <= hi:
            raise argparse.ArgumentTypeError(f"{text!r} must be an integer in [{lo}, {hi}]")
        return n

    parse.__name__ = "integer"
    return parse


SEED = count(0, SEED_MAX)


def plot_file(text: str) -> Path:
    """A figure path: a suffix matplotlib writes, in an existing writable folder."""
    try:
        return check_plot_file(text, name="file")
    except InputError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def out_folder(text: str) -> Path:
    """An output folder: a writable folder, or a new one under a writable folder."""
    try:
        return check_folder(text, name="folder")
    except InputError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def numbers(counts: tuple[int, ...]) -> Callable[[str], tuple[float, ...]]:
    """Comma-separated finite numbers, as many as one of `counts` ("1.2,0.9,-4.5,0.6")."""

    def parse(text: str) -> tuple[float, ...]:
        try:
            values = tuple(float(v) for v in text.split(","))
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a list of numbers") from None
        if len(values) not in counts:
            raise argparse.ArgumentTypeError(
                f"{text!r} must have {' or '.join(map(str, counts))} comma-separated numbers")
        if not all(math.isfinite(v) for v in values):
            raise argparse.ArgumentTypeError(f"{text!r} must be finite numbers")
        return values

    parse.__name__ = "numbers"
    return parse
