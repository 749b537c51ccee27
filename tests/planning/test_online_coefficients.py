"""The planner with online e_d, e_m (Section 9.1; `Planner._adopt`): a state carrying them is
predicted with them (against the predictor called with them, and DOP853 of eq. (35)), the
plan's post-impact flight uses them, small moves are ignored, and a state without them (the
setting off) changes nothing."""

from __future__ import annotations

import math
from dataclasses import replace
from types import SimpleNamespace

import numpy as np

from wambat.model.flight import simulate_reference
from wambat.planning import ObjectState, flight_kernel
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


def test_without_coefficients_nothing_changes(arm):
    state = true_state("pingpong", T0)
    assert math.isnan(state.e_d) and math.isnan(state.e_m)
    a, b = planner(arm), planner(arm)
    obj = a.config.obj
    plan_a = a.plan(state, at_rest(T0), T0)
    plan_b = b.plan(replace(state, e_d=-1.0, e_m=0.0), at_rest(T0), T0)   # refused: e_d < 0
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
