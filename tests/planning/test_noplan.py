"""Every kind of bad input to a cycle gives NoPlan with its reason, never an exception."""

from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from tests.planning.helpers import at_rest, planner, true_state
from wambat.errors import InputError
from wambat.planning import ArmState, NoPlan, ObjectState, PlannerSettings, Reason

T0 = 0.20


@pytest.fixture(scope="module")
def pl(arm):
    return planner(arm, mode="region", contact_samples=8, omega2_samples=8)


@pytest.fixture(scope="module")
def good():
    return true_state("pingpong", T0)


def _replace(state: ObjectState, **kw) -> ObjectState:
    fields = {k: getattr(state, k) for k in ("t", "position", "velocity", "theta", "omega",
                                             "converged")}
    return ObjectState(**{**fields, **kw})


@pytest.mark.parametrize("change", [
    {"position": np.array([np.nan, 0.4])},
    {"velocity": np.array([-3.0, np.inf])},
    {"position": np.array([1.0, 2.0, 3.0])},
    {"t": float("nan")},
])
def test_non_finite_or_misshapen_estimate(pl, good, change):
    result = pl.plan(_replace(good, **change), at_rest(T0), T0)
    assert isinstance(result, NoPlan) and result.reason is Reason.NON_FINITE_ESTIMATE


@pytest.mark.parametrize("change", [
    {"velocity": np.array([-1e6, 1e6])},
    {"omega": 1e9},
])
def test_implausible_estimate(pl, good, change):
    result = pl.plan(_replace(good, **change), at_rest(T0), T0)
    assert isinstance(result, NoPlan) and result.reason is Reason.IMPLAUSIBLE_ESTIMATE
    assert "limits" in result.detail


@pytest.mark.parametrize("rate", [-5000.0, -1e-3, 1e6])
def test_an_implausible_spin_decay_rate_is_refused_by_name(pl, good, rate):
    """A negative decay rate (a spin that grows: its exponential overflows for a large one)
    or an absurdly fast one gives IMPLAUSIBLE_ESTIMATE naming the rate, never an exception."""
    result = pl.plan(replace(good, decay_rate=rate), at_rest(T0), T0)
    assert isinstance(result, NoPlan) and result.reason is Reason.IMPLAUSIBLE_ESTIMATE
    assert "decay rate" in result.detail and f"{rate:.3g}" in result.detail


def test_an_object_far_away_is_out_of_reach(pl, good):
    result = pl.plan(_replace(good, position=np.array([1e12, 0.4])), at_rest(T0), T0)
    assert isinstance(result, NoPlan) and result.reason is Reason.OUT_OF_REACH


def test_an_object_without_the_estimate_fields_is_unusable(pl):
    result = pl.plan(SimpleNamespace(t=T0, position=[0.0, 0.0]), at_rest(T0), T0)
    assert isinstance(result, NoPlan) and result.reason is Reason.NON_FINITE_ESTIMATE
    assert "velocity" in result.detail


def test_untracked_rotation_of_a_non_ball_is_not_read_as_zero(arm):
    pl = planner(arm, "dumbbell", "pins", 2.6, mode="region", contact_samples=8,
                 omega2_samples=8)
    state = _replace(true_state("dumbbell", T0), theta=float("nan"), omega=float("nan"))
    result = pl.plan(state, at_rest(T0), T0)
    assert isinstance(result, NoPlan) and result.reason is Reason.NON_FINITE_ESTIMATE


def test_not_converged(pl, good):
    result = pl.plan(_replace(good, converged=False), at_rest(T0), T0)
    assert isinstance(result, NoPlan) and result.reason is Reason.NOT_CONVERGED


def test_batting_time_in_the_past(pl):
    """At t0 = 0.8 s the ball has passed the batting line (x = 0.3 m at 0.75 s)."""
    t0 = 0.80
    result = pl.plan(true_state("pingpong", t0), at_rest(t0), t0)
    assert isinstance(result, NoPlan) and result.reason is Reason.T_STAR_PAST


def test_every_batting_time_tried_too_soon(arm):
    """One try, δt tiny: at t0 = 0.74 s the only t* (0.75 s) is within the minimum swing."""
    pl = planner(arm, mode="region", contact_samples=8, omega2_samples=8, max_tries=3,
                 delta_t=1e-4, min_swing=0.05)
    t0 = 0.74
    result = pl.plan(true_state("pingpong", t0), at_rest(t0), t0)
    assert isinstance(result, NoPlan) and result.reason is Reason.T_STAR_PAST
    assert result.tries == 3


def test_object_beyond_reach(pl):
    """A throw far above the arm: predicted positions at every t* are out of reach."""
    state = true_state("pingpong", T0, batting_point=(0.3, 3.0))
    result = pl.plan(state, at_rest(T0), T0)
    assert isinstance(result, NoPlan) and result.reason is Reason.OUT_OF_REACH


def test_object_flying_away_never_reaches_the_batting_line(pl, good):
    away = _replace(good, velocity=-good.velocity)
    result = pl.plan(away, at_rest(T0), T0)
    assert isinstance(result, NoPlan) and result.reason is Reason.OUT_OF_REACH


@pytest.mark.parametrize("arm_state", [
    ArmState(t=T0, angle=np.array([np.nan, 1.6])),
    ArmState(t=T0, angle=np.array([0.0, 1.6]), velocity=np.array([0.0, 9.0])),  # beyond Ω2
    ArmState(t=T0, angle=np.array([-1.0, 1.6])),                                # beyond Φ1
    ArmState(t=T0 + 1.0, angle=np.array([0.0, 1.6])),                           # in the future
])
def test_bad_arm_state(pl, good, arm_state):
    result = pl.plan(good, arm_state, T0)
    assert isinstance(result, NoPlan) and result.reason is Reason.BAD_ARM_STATE


def test_unreachable_target_reports_the_task_constraint(arm, good):
    pl = planner(arm, target_x=60.0, mode="region", contact_samples=8, omega2_samples=8,
                 max_tries=1)
    result = pl.plan(good, at_rest(T0), T0)
    assert isinstance(result, NoPlan) and result.reason is Reason.NO_TASK


def test_settings_reject_bad_values_naming_them():
    with pytest.raises(InputError, match="mode = 'best' must be one of"):
        PlannerSettings(mode="best")
    with pytest.raises(InputError, match="omega2_samples = 1 must be an integer >= 2"):
        PlannerSettings(omega2_samples=1)
    with pytest.raises(InputError, match=r"planner setting\(s\) \['speed'\] unknown"):
        PlannerSettings().replace(speed=2)


def test_settings_file_is_the_default_and_names_unknown_keys(tmp_path):
    assert PlannerSettings.from_file() == PlannerSettings()   # config/planner.toml
    bad = tmp_path / "planner.toml"
    bad.write_text('mode = "region"\nspeed = 3\n')
    with pytest.raises(InputError, match="speed: is not a planner setting"):
        PlannerSettings.from_file(bad)
    bad.write_text('mode = "fast"\n')
    with pytest.raises(InputError, match="mode = 'fast' must be one of"):
        PlannerSettings.from_file(bad)
