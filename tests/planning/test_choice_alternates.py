"""Region mode's alternates (`Planner._alternates`, setting `choice_alternates`): when the
search's choice fails a check of its own (its swing's trajectory or jerk, its stop), other
found states of the region are tried through the same checks; the plan returned passes
every constraint re-checked independently. Paper mode keeps (65)'s choice alone."""

from __future__ import annotations

import numpy as np
import pytest

from tests.planning.helpers import at_rest, planner, true_state
from tests.planning.test_planner import recheck
from wambat.errors import InputError
from wambat.planning import NoPlan, Plan, PlannerSettings, Reason
from wambat.planning import planner as planner_module
from wambat.planning.second_contact import spread_choices
from wambat.planning.stopping import StopCheck, check_stop

T0 = 0.2


def _refuse_the_search_choices(monkeypatch, mode):
    """Make every state a search chooses fail `check_stop` (as a swing past J1's jerk limit:
    NO_TRAJECTORY); every other state gets the real check. Returns the chosen (φ, ω) seen."""
    chosen: list[np.ndarray] = []
    search = planner_module.SEARCHES[mode]

    def recording(space):
        region = search(space)
        if region.choice is not None:
            ch = region.choice
            chosen.append(np.r_[space.poses.phi[ch.pose], ch.omega1, ch.omega2])
        return region

    def refusing(limits, joints, tau):
        end = np.array([[float(np.asarray(x).reshape(-1)[0]) for x in j.sample(float(tau))]
                        for j in joints])                      # (2, 3) θ, ω, α at t*
        state = np.r_[end[:, 0], end[:, 1]]
        if any(np.allclose(state, c, rtol=0.0, atol=1e-9) for c in chosen):
            return StopCheck(False, (0, 0), (0.0, 0.0), (0.0, 0.0),
                             "J1 jerk past its limit (refused by the test)",
                             Reason.NO_TRAJECTORY)
        return check_stop(limits, joints, tau)

    monkeypatch.setitem(planner_module.SEARCHES, mode, recording)
    monkeypatch.setattr(planner_module, "check_stop", refusing)
    return chosen


def _cycle(arm, mode, alternates):
    pl = planner(arm, mode=mode, choice_alternates=alternates)
    pl._fast_checks = False     # the Python checks, where the refusal is made
    return pl, pl.plan(true_state("pingpong", T0), at_rest(T0), T0)


def test_a_refused_choice_is_replaced_by_a_region_state_that_passes_every_check(arm,
                                                                              monkeypatch):
    """The search's choice refused: with alternates the cycle returns another state of the
    region, at the first t*, which satisfies all sixteen constraints re-checked independently
    (`test_planner.recheck`: impact, flight, dense trajectories) and the real stop check."""
    chosen = _refuse_the_search_choices(monkeypatch, "region")
    pl, plan = _cycle(arm, "region", 4)
    assert isinstance(plan, Plan), plan
    assert len(chosen) == 1 and plan.tries == 1
    assert not np.allclose(np.r_[plan.phi, plan.omega], chosen[0], atol=1e-9)
    recheck(plan, pl, at_rest(T0))
    assert check_stop(pl.stop_limits, plan.trajectory.joints,
                      plan.t_star - plan.trajectory.t_start).ok


def test_without_alternates_or_in_paper_mode_the_refusal_stands(arm, monkeypatch):
    """choice_alternates = 0 (region) or paper mode: every t*'s choice refused, no plan: the
    cycle says NO_TRAJECTORY (or NO_STOP, a t* without a stoppable state)."""
    for mode, alternates in (("region", 0), ("paper", 4)):
        with monkeypatch.context() as patch:
            chosen = _refuse_the_search_choices(patch, mode)
            _, result = _cycle(arm, mode, alternates)
        assert len(chosen) >= 2, (mode, chosen)      # every t* tried chose, was refused
        assert isinstance(result, NoPlan), (mode, result)
        # the refusal, or a t* whose region holds no stoppable state (NO_STOP ranks later)
        assert result.reason in (Reason.NO_TRAJECTORY, Reason.NO_STOP), (mode, result)


def test_spread_choices_are_other_found_states_of_the_region(arm):
    """`spread_choices`: at most `count` states, none at the given (φ1, ω2), each a found
    cell of the region with ω1 solved; count 0: none."""
    from wambat.planning.search import region_search

    pl = planner(arm, mode="region")
    state = true_state("pingpong", T0)
    t_a = T0 + pl.config.tau_p
    start = pl._start(at_rest(T0), t_a)
    space = pl.space_at(pl.predict(state, pl.initial_t_star(state, at_rest(T0), t_a)),
                        start, t_a)
    region = region_search(space)
    ch = region.choice
    phi1 = float(space.poses.phi[ch.pose, 0])
    picks = spread_choices(space, region, phi1, ch.omega2, 5)
    assert 1 <= len(picks) <= 5
    cells = set(zip(np.asarray(region.cells_pose)[region.cells_found].tolist(),
                    np.asarray(region.cells_omega2)[region.cells_found].tolist(),
                    strict=True))
    for c in picks:
        assert (c.pose, c.omega2) in cells and (c.pose, c.omega2) != (ch.pose, ch.omega2)
        assert np.isfinite(c.omega1)
    assert spread_choices(space, region, phi1, ch.omega2, 0) == []


@pytest.mark.parametrize("value", [-1, 1.5])
def test_a_bad_choice_alternates_is_refused(value):
    with pytest.raises(InputError, match="choice_alternates"):
        PlannerSettings(choice_alternates=value)
