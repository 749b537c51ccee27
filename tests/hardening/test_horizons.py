"""Horizons: no predictor and no task test runs beyond MAX_HORIZON; the error names the value
and the constant, at once (these calls used to run for hours)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wambat.errors import InputError
from wambat.prediction import PREDICTORS, task_test
from wambat.prediction.predictors import MAX_HORIZON

STATE = dict(p0=[0.3, 0.4], v0=[4.0, 3.0], omega=20.0, e_d=0.1064, e_m=0.0149)
NAMES = sorted(PREDICTORS)


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("t", [[1e6], [0.1, 1e6], [[0.2], [1e300]], [MAX_HORIZON * 1.0001]])
def test_predict_refuses_a_time_beyond_the_horizon(name, t):
    with pytest.raises(InputError, match="MAX_HORIZON") as info:
        PREDICTORS[name].predict(**STATE, t=t)
    assert f"{np.max(t):g}" in str(info.value)


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("t_end", [1e6, [1.0, 1e7]])
def test_trajectory_refuses_an_end_beyond_the_horizon(name, t_end):
    with pytest.raises(InputError, match=r"t_end = .* MAX_HORIZON"):
        PREDICTORS[name].trajectory(**STATE, t_end=t_end)


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("t_max", [1e7, MAX_HORIZON + 1e-9, [0.5, 1e9]])
def test_task_test_refuses_a_search_beyond_the_horizon(name, t_max):
    with pytest.raises(InputError, match=r"t_max = .* MAX_HORIZON"):
        task_test(**STATE, d=[2.5, 1.0], t_max=t_max, predictor=name)


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("t", [[np.nan], [-1.0], [np.inf], ["1.0"]])
def test_other_bad_times_are_still_refused(name, t):
    with pytest.raises(InputError, match=r"^t = \[") as info:
        PREDICTORS[name].predict(**STATE, t=t)
    assert "MAX_HORIZON" not in str(info.value)  # named for what it is, not for its size


@pytest.mark.parametrize("name", NAMES)
def test_the_horizon_itself_is_allowed(name):
    p, v = PREDICTORS[name].predict(**STATE, t=[0.0, MAX_HORIZON])
    assert p.shape == (2, 2) and np.all(np.isfinite(p))
    cross = task_test(**STATE, d=[2.5, 1.0], t_max=MAX_HORIZON, predictor=name)
    assert bool(cross.found)


@settings(max_examples=60, deadline=None)
@given(st.floats(min_value=0.0, max_value=1e308, allow_nan=False))
def test_any_time_is_predicted_or_refused_by_the_horizon(t):
    try:
        p, _ = PREDICTORS["closed_form"].predict(**STATE, t=[t])
    except InputError as err:
        assert t > MAX_HORIZON and "MAX_HORIZON" in str(err)
    else:
        assert t <= MAX_HORIZON and p.shape == (1, 2)
