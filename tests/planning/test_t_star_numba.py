"""Line 7's first batting time compiled (`wambat.planning.t_star_numba`): bit for bit the
predictor's samples and the same interpolated t*, on random throws and the edge cases (never
reaching the line, already past it, a flight that is not finite)."""

from __future__ import annotations

import math

import numpy as np

from tests.planning.helpers import at_rest, planner
from wambat.planning import ObjectState


def _state(rng, name):
    x = rng.uniform(-0.5, 4.0)
    return ObjectState(t=rng.uniform(0.0, 0.5), position=np.array([x, rng.uniform(0.0, 1.2)]),
                       velocity=np.array([rng.uniform(-9.0, 3.0), rng.uniform(-2.0, 5.0)]),
                       theta=0.0, omega=0.0 if name == "pingpong" else rng.uniform(-30, 30))


def test_first_reach_equals_the_predictor(arm):
    rng = np.random.default_rng(3)
    kinds = {"found": 0, "none": 0, "past": 0}
    for name in ("pingpong", "dumbbell", "square"):
        pl = planner(arm, name, {"pingpong": "board", "dumbbell": "pins",
                                 "square": "net"}[name])
        assert pl._t_star_kernel is not None
        for _ in range(300):
            state = _state(rng, name)
            arm_state = at_rest(state.t)
            got = pl.initial_t_star(state, arm_state, state.t)
            ref = pl.initial_t_star(state, arm_state, state.t, compiled=False)
            if ref is None:
                assert got is None
                kinds["none"] += 1
            elif ref == -math.inf:
                assert got == -math.inf
                kinds["past"] += 1
            else:
                assert got == ref and type(got) is float
                kinds["found"] += 1
    assert min(kinds.values()) > 10, kinds


def test_first_reach_of_a_flight_that_is_not_finite(arm):
    pl = planner(arm)
    state = ObjectState(t=0.0, position=np.array([3.0, 0.5]), velocity=np.array([-1e200, 0.0]))
    assert math.isnan(pl.initial_t_star(state, at_rest(0.0), 0.0))
    assert math.isnan(pl.initial_t_star(state, at_rest(0.0), 0.0, compiled=False))


def test_other_incoming_predictors_use_the_predictor(arm):
    pl = planner(arm, incoming_predictor="closed_form")
    assert pl._t_star_kernel is None
    state = ObjectState(t=0.2, position=np.array([2.8, 0.9]), velocity=np.array([-5.2, 1.7]))
    t = pl.initial_t_star(state, at_rest(0.2), 0.2)
    assert t == pl.initial_t_star(state, at_rest(0.2), 0.2, compiled=False)
    assert 0.5 < t < 0.9
