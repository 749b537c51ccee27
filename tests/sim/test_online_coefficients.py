"""The closed loop's online coefficients (`EpisodeSettings.online_coefficients`): the estimator
is augmented with (e_d, e_m) under the planner's belief as its prior (never the world's draw),
its estimates reach the planner, and with the setting off the estimator is Table 2's."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

from wambat.config import load_object
from wambat.planning import PlannerSettings
from wambat.sim.closed_loop import EpisodeSettings, _estimator, run_episode


def test_off_is_table2_and_on_has_the_planners_belief_as_prior():
    obj = load_object("pingpong")
    off = _estimator(obj, False, PlannerSettings()).settings.ekf
    assert not off.estimate_coefficients and (off.e_d, off.e_m) == (obj.e_d, obj.e_m)
    belief = SimpleNamespace(belief_e_d=0.07, belief_e_m=0.03)
    on = _estimator(obj, True, belief).settings.ekf
    assert on.estimate_coefficients
    assert on.coefficient_prior == (obj.e_d, 0.07 * obj.e_d, obj.e_m, 0.03 * obj.e_m)


def test_the_planner_receives_the_online_estimates_only_when_on(arm):
    seen: dict[bool, list] = {False: [], True: []}

    def factory(on):
        class Recorder:     # plans nothing: the episode only streams its estimates here
            def plan(self, est, _arm, t0):
                seen[on].append((est.e_d, est.coefficient_sigma, est.converged))
                return SimpleNamespace(found=False, reason="recorded")
        return lambda *_: Recorder()

    world = None
    for on in (False, True):
        s = EpisodeSettings(online_coefficients=on, record_series=False, flight_time=0.6)
        ep = run_episode(s, 14, 0, np.random.default_rng(5), arm, factory(on))
        world = ep.true_coefficients["e_d"]
    obj = load_object("pingpong")
    assert all(e_d == obj.e_d and math.isnan(sig[0]) for e_d, sig, _ in seen[False])
    late = [(e_d, sig) for e_d, sig, conv in seen[True] if conv][-1]
    assert math.isfinite(late[1][0]) and late[1][0] < 0.05 * obj.e_d
    # the estimate moved from the prior (Table 2) towards the world's drawn e_d
    assert abs(late[0] - world) < abs(obj.e_d - world)


def test_the_best_configuration_estimates_online_unless_told():
    from wambat.cli.campaign import coefficients_online

    assert coefficients_online(None, "best") and coefficients_online(None, "best/camera=0")
    assert not coefficients_online(None, "paper") and not coefficients_online(None, "run")
    assert not coefficients_online("table2", "best") and coefficients_online("online", "paper")
