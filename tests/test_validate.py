"""Tests of the shared input validators (wambat.validate)."""

import math

import numpy as np
import pytest

from wambat.errors import InputError
from wambat.validate import finite_array, positive, positive_int


@pytest.mark.parametrize("value, expected", [(1, 1), (25, 25), (3.0, 3), (np.int64(7), 7)])
def test_positive_int_accepts_whole_numbers(value, expected):
    out = positive_int("bucket_knots", value)
    assert out == expected and type(out) is int


@pytest.mark.parametrize("value", [0, -25, 2.5, math.nan, math.inf, None, "25", True])
def test_positive_int_names_a_bad_value(value):
    with pytest.raises(InputError, match=r"^bucket_knots = .* must be an integer >= 1$") as err:
        positive_int("bucket_knots", value)
    assert repr(value) in str(err.value)


def test_positive_names_the_value():
    with pytest.raises(InputError, match=r"tau = -0\.5 must be > 0"):
        positive("tau", -0.5)
    with pytest.raises(InputError, match="tau = nan must be finite"):
        positive("tau", math.nan)


@pytest.mark.parametrize("value", ["0.4", b"0.4", True, np.bool_(True), np.array("0.4"),
                                   np.array(True)])
def test_scalars_reject_strings_and_bools(value):
    """A string or a bool is not read as a number ("0.4" as 0.4 s, True as 1 s)."""
    with pytest.raises(InputError, match=r"^tau = .* must be a number$"):
        positive("tau", value)


@pytest.mark.parametrize("value", [["0.8", "0.5"], [True, False], np.array(["1", "2"])])
def test_arrays_reject_strings_and_bools(value):
    with pytest.raises(InputError, match=r"^terminal = .* must be an array of numbers$"):
        finite_array("terminal", value)


def test_scalars_accept_numpy_numbers():
    assert positive("tau", np.float32(0.5)) == 0.5
    assert positive("tau", np.int64(2)) == 2.0


def test_finite_array_checks_trailing_or_exact_shape():
    """Trailing axes by default (batches pass); with exact=True no leading axes."""
    assert finite_array("start", np.zeros((4, 2, 3)), shape=(2, 3)).shape == (4, 2, 3)
    assert finite_array("start", [[0.0] * 3] * 2, shape=(2, 3), exact=True).shape == (2, 3)
    with pytest.raises(InputError, match=r"start has shape \(1, 2, 3\), expected shape \(2, 3\)"):
        finite_array("start", np.zeros((1, 2, 3)), shape=(2, 3), exact=True)
    with pytest.raises(InputError, match=r"expected trailing shape \(n, 2\)"):
        finite_array("p", np.zeros((3, 3)), shape=(None, 2))
