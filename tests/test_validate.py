"""Tests of the shared input validators (wambat.validate)."""

import math

import numpy as np
import pytest

from wambat.errors import InputError
from wambat.validate import (
    MAX_BATCH,
    array_within,
    batch_size,
    choice,
    finite,
    finite_array,
    integer,
    limit_range,
    positive,
    positive_int,
    real_array,
    time_axis,
)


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


def test_complex_is_not_a_real_number():
    """Complex values raise (float() would drop the imaginary part with a warning only)."""
    for value in (1j, np.complex128(1.0), np.array(2 + 0j)):
        with pytest.raises(InputError, match="must be a real number, not complex"):
            finite("mu", value)
    with pytest.raises(InputError, match=r"v = \[1\.\+0\.j 2\.\+0\.j\] must be real"):
        finite_array("v", [1 + 0j, 2])


def test_real_array_allows_nan_but_checks_type_and_shape():
    assert np.isnan(real_array("n", [np.nan, 1.0], shape=(2,))).sum() == 1
    with pytest.raises(InputError, match=r"n has shape \(3,\), expected trailing shape \(2\)"):
        real_array("n", [0.0, 1.0, 0.0], shape=(2,))
    with pytest.raises(InputError, match="n = .* must be an array of numbers"):
        real_array("n", ["0", "1"])


def test_finite_array_fast_path_returns_the_same_array_and_checks_it():
    """A small float64 array of exactly the shape is returned as is; a NaN in it raises."""
    a = np.zeros((2, 3))
    assert finite_array("start", a, shape=(2, 3), exact=True) is a
    a[1, 2] = math.nan
    with pytest.raises(InputError, match="(?s)start = .* must be finite"):
        finite_array("start", a, shape=(2, 3), exact=True)


def test_integer_with_a_minimum():
    assert integer("gridpoints", 3.0, minimum=3) == 3
    for bad in (2, 3.5, np.bool_(True), "5"):
        with pytest.raises(InputError, match=r"gridpoints = .* must be an integer >= 3"):
            integer("gridpoints", bad, minimum=3)


def test_choice_lists_the_valid_options():
    assert choice("method", "rnea", ("closed_form", "rnea")) == "rnea"
    with pytest.raises(InputError, match="method = 'aba' is unknown; valid: closed_form, rnea"):
        choice("method", "aba", ("closed_form", "rnea"))
    with pytest.raises(InputError, match="method = 1 is unknown"):
        choice("method", 1, ("closed_form", "rnea"))


def test_batch_size_names_the_limit():
    assert batch_size("the batch", MAX_BATCH) == MAX_BATCH
    with pytest.raises(InputError, match=f"the batch has {MAX_BATCH + 1} elements, more than "
                                         f"the limit of {MAX_BATCH}"):
        batch_size("the batch", MAX_BATCH + 1)


def test_limit_range_allows_infinite_ends_but_not_nan():
    assert limit_range("limits.jerk", (-math.inf, math.inf)) == (-math.inf, math.inf)
    for bad in ((math.nan, 1.0), (1.0, -1.0), (0.0, 0.0)):
        with pytest.raises(InputError, match=r"limits\.jerk = \[.*\] must have min < max"):
            limit_range("limits.jerk", bad)
    for bad in ((True, 2.0), ("0", "1"), (1j, 2.0), (1.0,), 3.0):
        with pytest.raises(InputError, match=r"limits\.jerk = "):
            limit_range("limits.jerk", bad)


def test_array_within_names_the_first_value_outside():
    assert array_within("start.angle", [0.1, 0.2], -1.0, 1.0).tolist() == [0.1, 0.2]
    assert array_within("start.angle", np.array([1, 0]), -1.0, 1.0).dtype == float
    with pytest.raises(InputError, match=r"start\.angle = 1\.5 lies outside the joint range"):
        array_within("start.angle", [0.1, 1.5], -1.0, 1.0)
    for bad in ("0.5", True, 0.5j, [0.1, math.nan]):
        with pytest.raises(InputError, match=r"start\.angle = "):
            array_within("start.angle", bad, -1.0, 1.0)


def test_time_axis_needs_a_last_axis_of_non_negative_times():
    assert time_axis("t", [0.0, 0.1], (3,)).shape == (2,)
    with pytest.raises(InputError, match="t = 0.1 must be an array of times"):
        time_axis("t", 0.1)
    with pytest.raises(InputError, match=r"t = \[ 0\.  -0\.1\] must be >= 0"):
        time_axis("t", [0.0, -0.1])
    with pytest.raises(InputError, match=r"t has shape \(4, 2\), which does not broadcast"):
        time_axis("t", np.zeros((4, 2)), (3,))
