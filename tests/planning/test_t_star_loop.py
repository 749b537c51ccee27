"""Algorithm 1's t* loop (`Planner._search`, `Planner.plan_at`): the shortcuts it takes give
the answers the full search would give."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from tests.planning.helpers import at_rest, planner, true_state
from wambat.planning import NoPlan, Reason
from wambat.planning import planner as planner_module
from wambat.planning.planner import SEARCHES, _empty_reason
from wambat.trajectory import IntervalUnion

T0 = 0.20   # [s] the demo throw's planning frame


def _first_space(pl):
    """The ball's state space at the cycle's first t*, with what `plan_at` needs."""
    state = true_state("pingpong", T0)
    arm_state = at_rest(T0)
    t_a = T0 + pl.config.tau_p
    start = pl._start(arm_state, t_a)
    pred = pl.predict(state, pl.initial_t_star(state, arm_state, t_a))
    return pl.space_at(pred, start, t_a), pred, start, t_a


@pytest.mark.parametrize("mode", ["paper", "region"])
def test_no_reachable_omega2_is_the_searchs_answer_without_the_search(arm, mode, monkeypatch):
    """When step 1 leaves no ω2 at any pose, `plan_at` answers NO_OMEGA2 at once; the search,
    run on the same space, finds no state and names the same constraint."""
    pl = planner(arm, mode=mode)
    space, pred, start, t_a = _first_space(pl)
    nan = np.full(space.reach2.lo.shape, np.nan)
    empty = replace(space, reach2=IntervalUnion(nan, nan))
    assert bool(np.all(empty.reach2.is_empty())) and space.poses.count > 0
    region = SEARCHES[mode](empty)
    assert region.choice is None and _empty_reason(region) is Reason.NO_OMEGA2

    def no_search(_space):
        raise AssertionError("the search ran on a space without reachable ω2")

    monkeypatch.setattr(pl, "space_at", lambda *_: empty)
    monkeypatch.setitem(planner_module.SEARCHES, mode, no_search)
    result = pl.plan_at(pred, start, T0, t_a)
    assert isinstance(result, NoPlan)
    assert result.reason is Reason.NO_OMEGA2
    assert result.detail == f"t* = {pred.t:.4f} s"


def test_reachable_omega2_still_searched(arm, monkeypatch):
    """A space with reachable ω2 goes through the search (the shortcut does not fire)."""
    pl = planner(arm, mode="paper")
    space, pred, start, t_a = _first_space(pl)
    assert not bool(np.all(space.reach2.is_empty()))
    calls = []
    search = SEARCHES["paper"]
    monkeypatch.setitem(planner_module.SEARCHES, "paper",
                        lambda s: calls.append(1) or search(s))
    pl.plan_at(pred, start, T0, t_a)
    assert calls == [1]
