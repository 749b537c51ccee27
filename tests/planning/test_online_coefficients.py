"""The planner with online e_d, e_m (Section 9.1; `Planner._adopt`): a state carrying them is
predicted with them (against the predictor called with them, and DOP853 of eq. (35)), the
plan's post-impact flight uses them, small moves are ignored, and a state without them (the
setting off) changes nothing."""

from __future__ import annotations

import math
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from wambat.model.flight import simulate_reference
from wambat.planning import NoPlan, ObjectState, Plan, Reason, flight_kernel
from wambat.planning.planner import COEFFICIENT_STEP

from .helpers import at_rest, planner, true_state

T0 = 0.2


def _online(state: ObjectState, f_d: float, f_m: float, table2) -> ObjectState:
    return replace(state, e_d=f_d * table2.e_d, e_m=f_m * table2.e_m)


def test_a_state_with_coefficients_is_predicted_with_them(arm):
    pl = planner(arm)
    t2 = pl.config.obj
    state = _online(true_state("pingpong", T0), 1.08, 0.93, t2)
    result = pl.plan(state, at_rest(T0), T0)
    assert result.found
    assert pl.coefficient_updates == 1
    assert (pl.config.obj.e_d, pl.config.obj.e_m) == (state.e_d, state.e_m)
    assert pl.table2 is t2 and (t2.e_d, t2.e_m) != (state.e_d, state.e_m)
    for t_star in (0.45, 0.7, 0.9):
        dt = t_star - T0
        pred = pl.predict(state, t_star)
        p, v = flight_kernel.predict_one(state.position, state.velocity, 0.0, state.e_d,
                                         state.e_m, dt)
        assert np.array_equal(pred.position, p) and np.array_equal(pred.velocity, v)
        ref_p, ref_v = simulate_reference(state.position, state.velocity, 0.0, state.e_d,
                                          state.e_m, np.array([dt]))
        assert np.allclose(pred.position, ref_p[-1], atol=1e-6)
        assert np.allclose(pred.velocity, ref_v[-1], atol=1e-6)
        p2, _ = flight_kernel.predict_one(state.position, state.velocity, 0.0, t2.e_d, t2.e_m,
                                          dt)
        assert not np.allclose(pred.position, p2, atol=1e-4)   # Table 2's differs visibly
    # line 7's t*: the compiled kernel and the predictor with the online coefficients agree
    t_k = pl.initial_t_star(state, at_rest(T0), T0 + 0.01)
    t_p = pl.initial_t_star(state, at_rest(T0), T0 + 0.01, compiled=False)
    assert t_k is not None and abs(t_k - t_p) < 1e-9
    # the plan's post-impact flight under the online coefficients reaches d (DOP853 of (35))
    post_p, _ = simulate_reference(result.object_at_t_star.position, result.velocity_after,
                                   result.spin_after, state.e_d, state.e_m,
                                   np.array([result.crossing_time]))
    assert np.allclose(post_p[-1], result.predicted_crossing, atol=2e-3)
    table2_p, _ = simulate_reference(result.object_at_t_star.position, result.velocity_after,
                                     result.spin_after, t2.e_d, t2.e_m,
                                     np.array([result.crossing_time]))
    assert not np.allclose(table2_p[-1], result.predicted_crossing, atol=2e-3)
    assert abs(result.miss) <= 1e-3


def test_small_moves_are_ignored_and_large_ones_drop_the_kept_tables(arm):
    pl = planner(arm, reuse_shift=0.02)
    t2 = pl.config.obj
    state = _online(true_state("pingpong", T0), 1.05, 1.0, t2)
    pl.plan(state, at_rest(T0), T0)
    kept = pl.tables
    used = pl.config.obj
    nudge = replace(state, e_d=state.e_d + 0.5 * COEFFICIENT_STEP * t2.e_d)
    pl.plan(nudge, at_rest(T0), T0)
    assert pl.coefficient_updates == 1 and pl.config.obj is used and pl.tables is kept
    jump = replace(state, e_d=state.e_d + 2.0 * COEFFICIENT_STEP * t2.e_d)
    pl.plan(jump, at_rest(T0), T0)
    assert pl.coefficient_updates == 2 and pl.config.obj.e_d == jump.e_d
    assert pl.tables is not kept
    # the next plan is the one a fresh planner makes with the jump's coefficients (the new
    # tables are built on them, not on the old ones)
    fresh = planner(arm, reuse_shift=0.02)
    again, first = pl.plan(jump, at_rest(T0), T0), fresh.plan(jump, at_rest(T0), T0)
    assert fresh.config.obj.e_d == jump.e_d
    assert again.t_star == first.t_star and np.array_equal(again.omega, first.omega)
    assert np.array_equal(again.predicted_crossing, first.predicted_crossing)


def test_a_state_without_coefficients_after_online_ones_predicts_with_table2(arm):
    """An estimate that carries none (it used Table 2's) after one that did: the planner goes
    back to Table 2's, and plans as a planner that never saw the online ones."""
    pl, fresh = planner(arm), planner(arm)
    t2 = pl.config.obj
    state = true_state("pingpong", T0)
    pl.plan(_online(state, 1.08, 0.93, t2), at_rest(T0), T0)
    assert pl.config.obj.e_d != t2.e_d
    back, ref = pl.plan(state, at_rest(T0), T0), fresh.plan(state, at_rest(T0), T0)
    assert pl.config.obj is t2 and pl.coefficient_updates == 2
    assert back.t_star == ref.t_star and np.array_equal(back.omega, ref.omega)


@pytest.mark.parametrize("e_d, e_m", [(-1.0, 1.0), (1.6, 1.0), (1.0, 1.6), (1.0, -0.2),
                                      (math.inf, 1.0), (1.0, math.nan), (50.0, 1.0)])
def test_implausible_online_coefficients_are_refused_and_never_adopted(arm, e_d, e_m):
    """Beyond MAX_COEFFICIENT_CHANGE of Table 2's (or not finite, or one of the two missing):
    NoPlan(IMPLAUSIBLE_ESTIMATE) naming them, and the planner keeps Table 2's."""
    pl = planner(arm)
    t2 = pl.config.obj
    state = true_state("pingpong", T0)
    result = pl.plan(_online(state, e_d, e_m, t2), at_rest(T0), T0)
    assert isinstance(result, NoPlan) and result.reason is Reason.IMPLAUSIBLE_ESTIMATE
    assert "online coefficients" in result.detail
    assert pl.config.obj is t2 and pl.coefficient_updates == 0
    assert pl.plan(state, at_rest(T0), T0).found


@pytest.mark.parametrize("field, value", [("e_d", "x"), ("e_d", None), ("e_m", [1.0]),
                                          ("omega_sigma", "x"), ("covariance", "bad"),
                                          ("covariance", {"a": 1.0}),
                                          ("covariance", [[1.0, 2.0], [3.0]])])
def test_a_malformed_field_never_raises(arm, field, value):
    """plan() on a state whose coefficient, σ_ω or covariance is not a number (or array):
    a NoPlan saying why, or a plan that does not read it; never an exception."""
    pl = planner(arm, region_choice="robust", mode="region")
    result = pl.plan(replace(true_state("pingpong", T0), **{field: value}), at_rest(T0), T0)
    assert isinstance(result, (Plan, NoPlan))
    if field in ("e_d", "e_m"):
        assert result.reason is Reason.IMPLAUSIBLE_ESTIMATE


def test_without_coefficients_nothing_changes(arm):
    state = true_state("pingpong", T0)
    assert math.isnan(state.e_d) and math.isnan(state.e_m)
    a, b = planner(arm), planner(arm)
    obj = a.config.obj
    plan_a = a.plan(state, at_rest(T0), T0)
    plan_b = b.plan(replace(state, e_d=math.nan, e_m=math.nan), at_rest(T0), T0)
    assert a.coefficient_updates == b.coefficient_updates == 0 and a.config.obj is obj
    for x, y in ((plan_a.phi, plan_b.phi), (plan_a.omega, plan_b.omega),
                 (plan_a.predicted_crossing, plan_b.predicted_crossing)):
        assert np.array_equal(x, y)
    assert plan_a.t_star == plan_b.t_star


def test_from_estimate_takes_the_coefficients_only_when_estimated():
    base = dict(t=0.1, position=np.zeros(2), velocity=np.ones(2), e_d=0.11, e_m=0.015)
    fixed = ObjectState.from_estimate(SimpleNamespace(**base,
                                                      coefficient_sigma=(math.nan, math.nan)))
    assert math.isnan(fixed.e_d) and math.isnan(fixed.e_m)
    online = ObjectState.from_estimate(SimpleNamespace(**base, coefficient_sigma=(1e-3, 1e-3)))
    assert (online.e_d, online.e_m) == (0.11, 0.015)
    bare = ObjectState.from_estimate(SimpleNamespace(t=0.1, position=np.zeros(2),
                                                     velocity=np.ones(2)))
    assert math.isnan(bare.e_d) and math.isnan(bare.e_m)
