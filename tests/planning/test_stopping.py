"""The stop constraint (`wambat.planning.stopping`), the seventeenth: a returned state is one
the arm can stop from, re-checked by ruckig's own time-optimal stop; a cycle whose every state
fails it says NO_STOP."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
import ruckig

from tests.planning.helpers import at_rest, planner, true_state
from wambat.planning import NoPlan, Plan, Reason
from wambat.planning.stopping import StopLimits, check_stop, stop_ranges

T0 = 0.20


@dataclass(frozen=True)
class _End:
    """A joint trajectory that is at (θ, ω, α) at s = tau (all that `check_stop` samples)."""

    state: tuple[float, float, float]

    def sample(self, s):
        return tuple(np.full(np.shape(s), x) for x in self.state)


def recheck_stop(plan: Plan, arm) -> None:
    """The independent re-check: from the plan's state at t* (its trajectory sampled there),
    ruckig's time-optimal stop (velocity interface, the arm's Ψ and jerk limits), sampled
    every 0.5 ms, keeps each joint within its velocity range and inside the WAM's stops."""
    q, qd, qdd = plan.trajectory.sample(np.array(plan.t_star))
    ranges = stop_ranges(arm)
    s = np.linspace(plan.trajectory.t_start, plan.t_star, 2001) - plan.trajectory.t_start
    for k in range(2):                        # the swing's jerk, which the arm also checks
        jerk = plan.trajectory.joints[k].jerk(s)
        assert arm.limits[k].jerk[0] - 1e-9 <= jerk.min() <= jerk.max() \
            <= arm.limits[k].jerk[1] + 1e-9, (k, jerk.min(), jerk.max())
    for k in range(2):
        lim = arm.limits[k]
        otg, inp, out = ruckig.Ruckig(1), ruckig.InputParameter(1), ruckig.Trajectory(1)
        inp.control_interface = ruckig.ControlInterface.Velocity
        inp.current_position, inp.current_velocity = [float(q[k])], [float(qd[k])]
        inp.current_acceleration = [float(qdd[k])]
        inp.target_velocity, inp.target_acceleration = [0.0], [0.0]
        inp.max_velocity, inp.max_acceleration = [100.0], [lim.acceleration[1]]
        inp.max_jerk = [lim.jerk[1]]
        assert otg.calculate(inp, out) == ruckig.Result.Working
        samples = np.array([out.at_time(t)[:2] for t in np.arange(0.0, out.duration, 5e-4)]
                           + [out.at_time(out.duration)[:2]])[:, :, 0]
        assert ranges[k][0] - 1e-6 <= samples[:, 0].min() <= samples[:, 0].max() \
            <= ranges[k][1] + 1e-6, (k, samples[:, 0].min(), samples[:, 0].max())
        assert lim.velocity[0] - 1e-6 <= samples[:, 1].min() <= samples[:, 1].max() \
            <= lim.velocity[1] + 1e-6, (k, samples[:, 1].min(), samples[:, 1].max())


def test_the_state_the_arm_refused_fails_the_stop_constraint(arm):
    limits = StopLimits.of(arm)
    bad = check_stop(limits, (_End((1.0, 0.5, 1.0)), _End((1.0, -3.42, -51.0))), 0.3)
    assert not bad.ok and bad.reasons == (0, 2) and "J2" in bad.detail and "velocity" in bad.detail
    good = check_stop(limits, (_End((1.0, 0.5, 1.0)), _End((1.0, -3.0, -51.0))), 0.3)
    assert good.ok and good.detail == "" and all(d > 0 for d in good.duration)
    near = check_stop(limits, (_End((1.0, 0.5, 1.0)), _End((2.85, 4.0, 0.0))), 0.3)
    assert near.reasons == (0, 3) and near.stop_angle[1] > limits.ranges[1][1]


def test_joint2_filter_equals_the_check_on_the_quartic(arm):
    """`joint2_can_stop`'s closed-form α* of (59) gives the verdicts of `check_stop` on the
    generator's own quartics, cell by cell."""
    from wambat.planning.stopping import joint2_can_stop
    from wambat.trajectory import StartState, Terminal
    from wambat.trajectory.quartic import QuarticTrajectory, coefficients

    start = (StartState(0.0, 0.0, 0.0), StartState(1.6, 0.3, -2.0))
    tau = 0.4
    rng = np.random.default_rng(5)
    phi = np.stack([np.zeros(300), rng.uniform(0.5, 2.8, 300)], axis=1)
    w2 = rng.uniform(-5.0, 5.0, 300)
    limits = StopLimits.of(arm)
    got = joint2_can_stop(_fake_space(start, tau, phi), np.arange(300), w2, limits)
    assert 20 < got.sum() < 280
    for i in range(300):
        c = coefficients(start[1], Terminal(float(phi[i, 1]), float(w2[i])), tau)
        j2 = QuarticTrajectory(np.asarray(c), tau, np.array(True), np.array(0))
        check = check_stop(limits, (_End((0.0, 0.0, 0.0)), j2), tau)
        assert check.ok == bool(got[i]), i


def test_a_swing_beyond_the_jerk_limit_is_no_trajectory(arm):
    from wambat.trajectory import StartState, Terminal
    from wambat.trajectory.quartic import QuarticTrajectory, coefficients

    limits = StopLimits.of(arm)

    def quartic(k, target, speed, tau):
        c = coefficients(StartState(0.5 if k == 0 else 1.2, 0.0, 0.0), Terminal(target, speed),
                         tau)
        return QuarticTrajectory(np.asarray(c), tau, np.array(True), np.array(0))

    fast = (quartic(0, 0.52, 0.0, 0.2), quartic(1, 1.3, 0.5, 0.2))   # J1's jerk: −120 rad/s³
    check = check_stop(limits, fast, 0.2)
    assert not check.ok and check.reason is Reason.NO_TRAJECTORY and "J1 swing jerk" in check.detail
    slow = (quartic(0, 0.55, 0.2, 0.5), quartic(1, 1.3, 0.5, 0.5))
    check = check_stop(limits, slow, 0.5)
    assert check.ok, check.detail


def test_stop_ranges_are_the_config_cut_to_the_wam_stops(arm):
    ranges = stop_ranges(arm)
    assert ranges[0][0] == pytest.approx(-0.34757, abs=1e-5)      # WAM J2's stop, not Φ1's
    assert ranges[1][1] == pytest.approx(2.9077, abs=1e-4)         # WAM J4's stop


@pytest.mark.parametrize("mode", ["paper", "region"])
def test_returned_plans_can_stop(arm, mode):
    pl = planner(arm, mode=mode)
    plan = pl.plan(true_state("pingpong", T0), at_rest(T0), T0)
    assert isinstance(plan, Plan), plan
    recheck_stop(plan, arm)


def test_a_cycle_emptied_by_the_stop_constraint_says_no_stop(arm, monkeypatch):
    """With the joint stops moved to a hair around the rest pose no state can stop inside
    them: every t* tried ends at the stop constraint and the cycle reports NO_STOP."""
    from wambat.planning import planner as planner_module

    tight = StopLimits((arm.limits[0], arm.limits[1]), ((-0.01, 0.01), (1.59, 1.61)))
    monkeypatch.setattr(planner_module.StopLimits, "of", classmethod(lambda cls, a: tight))
    pl = planner(arm)                    # the default path: the compiled checks first
    result = pl.plan(true_state("pingpong", T0), at_rest(T0), T0)
    assert isinstance(result, NoPlan) and result.reason is Reason.NO_STOP
    assert "can stop" in result.detail


def _fake_space(start, tau, phi):
    @dataclass(frozen=True)
    class _Poses:
        phi: np.ndarray

    @dataclass(frozen=True)
    class _Space:
        start: tuple
        tau: float
        poses: _Poses

    return _Space(start, tau, _Poses(phi))


@pytest.mark.parametrize("j2_start, tau", [((1.6, 0.0, 0.0), 0.4), ((1.6, 0.3, -2.0), 0.4),
                                           ((1.2, -1.5, 20.0), 0.15), ((2.0, 2.0, -30.0), 0.6)])
def test_joint2_band_is_the_velocity_and_acceleration_verdict_on_dense_omega2(arm, j2_start,
                                                                              tau):
    """`joint2_band`'s closed form holds exactly the ω2 whose quartic's end J2 stops from
    within its velocity and acceleration limits (`stop_reasons` codes other than 1 and 2), on
    2001 ω2 across [−8, 8] rad/s for each of 40 poses; only within 1e-6 rad/s of its ends may
    the two disagree. Every ω2 `joint2_can_stop` accepts is in the band."""
    from wambat.planning.stopping import joint2_band, joint2_can_stop
    from wambat.trajectory import StartState
    from wambat.trajectory.follow_through import stop_reasons

    rng = np.random.default_rng(11)
    phi = np.stack([np.zeros(40), rng.uniform(-0.8, 2.8, 40)], axis=1)
    space = _fake_space((StartState(0.0, 0.0, 0.0), StartState(*j2_start)), tau, phi)
    limits = StopLimits.of(arm)
    lo, hi = joint2_band(space, limits)
    w2 = np.linspace(-8.0, 8.0, 2001)
    pose = np.repeat(np.arange(40), w2.size)
    cells = np.tile(w2, 40)
    th, om, al = (float(x) for x in j2_start)
    D = phi[pose, 1] - th - om * tau - 0.5 * al * tau * tau
    alpha = al + (6.0 * (cells - om - al * tau) * tau - 12.0 * D) / (tau * tau)
    codes, _ = stop_reasons(phi[pose, 1], cells, alpha, limits.joints[1], limits.ranges[1])
    verdict = (codes != 1) & (codes != 2)
    inside = (cells >= lo[pose]) & (cells <= hi[pose])
    near = (np.abs(cells - lo[pose]) < 1e-6) | (np.abs(cells - hi[pose]) < 1e-6)
    assert 0 < verdict.sum() < verdict.size
    assert np.array_equal(verdict[~near], inside[~near])
    ok = joint2_can_stop(space, pose, cells, limits)
    assert np.all(inside[ok])


def test_joint2_band_is_empty_when_rest_is_outside_the_velocity_range(arm):
    from dataclasses import replace

    from wambat.planning.stopping import joint2_band
    from wambat.trajectory import StartState

    limits = StopLimits.of(arm)
    moving = StopLimits((limits.joints[0], replace(limits.joints[1], velocity=(4.9, 5.0))),
                        limits.ranges)
    space = _fake_space((StartState(0.0, 0.0, 0.0), StartState(1.6, 0.0, 0.0)), 0.4,
                        np.array([[0.0, 1.0], [0.0, 2.0]]))
    lo, hi = joint2_band(space, moving)
    assert np.all(lo > hi)


def test_the_cut_space_is_step_1_reach_intersected_with_the_band(arm):
    """`stoppable_space` cuts each pose's reachable ω2 (step 1) to the band: the same set as
    `IntervalUnion.intersect`, kept intervals first; both searches over it find only cells
    whose J2 verdict (velocity, acceleration) is within the limits (but at the band's ends,
    where paper mode's tracked bounds sit)."""
    from wambat.planning.search import paper_search, region_search
    from wambat.planning.stopping import joint2_band, stoppable_space
    from wambat.trajectory import IntervalUnion
    from wambat.trajectory.follow_through import stop_reasons

    pl = planner(arm, mode="region")
    state = true_state("pingpong", T0)
    t_a = T0 + pl.config.tau_p
    start = pl._start(at_rest(T0), t_a)
    t_star = pl.initial_t_star(state, at_rest(T0), t_a)
    limits = StopLimits.of(arm)
    space = pl.space_at(pl.predict(state, t_star), start, t_a)
    cut, kept = stoppable_space(space, limits)
    assert kept
    band = IntervalUnion.from_bounds(*joint2_band(space, limits))
    want = space.reach2.intersect(band)
    for row in range(space.poses.count):
        assert cut.reach2[row].to_list() == want[row].to_list()
    assert float(np.sum(cut.reach2.measure())) < float(np.sum(space.reach2.measure()))
    for search in (region_search, paper_search):
        region = search(cut)
        p, w2 = region.cells_pose[region.cells_found], region.cells_omega2[region.cells_found]
        assert p.size
        tau = cut.tau
        s2 = cut.start[1]
        phi2 = cut.poses.phi[p, 1]
        D = phi2 - s2.angle - s2.velocity * tau - 0.5 * s2.acceleration * tau * tau
        alpha = s2.acceleration + (6.0 * (w2 - s2.velocity - s2.acceleration * tau) * tau
                                   - 12.0 * D) / (tau * tau)
        codes, _ = stop_reasons(phi2, w2, alpha, limits.joints[1], limits.ranges[1])
        lo, hi = joint2_band(cut, limits)       # the band's ends (widened by 1e-9) excepted
        edge = (np.abs(w2 - lo[p]) < 1e-6) | (np.abs(w2 - hi[p]) < 1e-6)
        assert np.all(((codes != 1) & (codes != 2)) | edge), codes
        assert np.all((w2 >= lo[p]) & (w2 <= hi[p]))


def test_a_t_star_with_no_stoppable_omega2_is_no_stop_before_the_search(arm, monkeypatch):
    """J2's velocity range moved off rest: no ω2 of any pose is in the band, so each t*
    returns NO_STOP without searching (the search is not called)."""
    from dataclasses import replace

    from wambat.planning import planner as planner_module

    real = StopLimits.of(arm)
    moving = StopLimits((real.joints[0], replace(real.joints[1], velocity=(4.9, 5.0))),
                        real.ranges)
    monkeypatch.setattr(planner_module.StopLimits, "of", classmethod(lambda cls, a: moving))

    def no_search(space):
        raise AssertionError("searched")

    monkeypatch.setitem(planner_module.SEARCHES, "region", no_search)
    result = planner(arm, mode="region").plan(true_state("pingpong", T0), at_rest(T0), T0)
    assert isinstance(result, NoPlan) and result.reason is Reason.NO_STOP
    assert "J2 can stop from" in result.detail


def test_a_choice_joint1_cannot_stop_from_is_not_returned(arm, monkeypatch):
    """`stoppable_choice` asks J1 too (from its solved ω1): with J1's verdict refused for
    every state, no choice is returned and the cycle says NO_STOP; with it allowed the same
    cycle plans."""
    from wambat.planning import stopping

    real = stopping._joint_stops
    assert isinstance(planner(arm).plan(true_state("pingpong", T0), at_rest(T0), T0), Plan)
    monkeypatch.setattr(stopping, "_joint_stops",
                        lambda space, k, pose, w, limits: k == 1 and real(space, k, pose, w,
                                                                          limits))
    pl = planner(arm)
    pl._fast_checks = False   # the Python checks (the compiled ones: test_chosen_numba.py)
    result = pl.plan(true_state("pingpong", T0), at_rest(T0), T0)
    assert isinstance(result, NoPlan) and result.reason is Reason.NO_STOP
