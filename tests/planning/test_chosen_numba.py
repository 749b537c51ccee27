"""The chosen state's compiled checks (`wambat.planning.chosen_numba`) against their Python
references — `check_one` (the quartic's (61)-(64)), `follow_through.scalar_reason` (the stop),
`stopping.check_stop` (the stop from the sampled end and the swing's jerk) — and the planner's
fast path against its Python path: the same plans, bit for bit, over replanned flights."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.planning.helpers import SCENARIOS, at_rest, planner, true_state
from wambat.planning import Plan, Replanner
from wambat.planning import chosen_numba as cn
from wambat.planning.planner import _limits_array, _quartic_one
from wambat.planning.stopping import StopLimits, _alpha_star, check_stop
from wambat.trajectory import StartState, Terminal
from wambat.trajectory.follow_through import magnitudes, scalar_reason
from wambat.trajectory.quartic import QuarticGenerator, check_one, coefficients

RNG_SEED = 7


def _random_states(arm, rng, n):
    """n swings (start (2, 3), φ (2,), ω (2,), τ): starts inside the limits, ends spread over
    and somewhat past the ranges so that every flag and stage occurs."""
    lim = arm.limits
    out = []
    for _ in range(n):
        start = np.array([[rng.uniform(*lim[k].angle), rng.uniform(*lim[k].velocity) * 0.5,
                           rng.uniform(*lim[k].acceleration) * 0.3] for k in range(2)])
        phi = np.array([rng.uniform(lim[k].angle[0] - 0.3, lim[k].angle[1] + 0.3)
                        for k in range(2)])
        omega = np.array([rng.uniform(lim[k].velocity[0] * 1.1, lim[k].velocity[1] * 1.1)
                          for k in range(2)])
        tau = rng.uniform(0.03, 0.6)
        out.append((start, phi, omega, tau))
    return out


def test_quartic_flags_equal_check_one(arm):
    rng = np.random.default_rng(RNG_SEED)
    L = _limits_array(arm.limits)
    flags = set()
    for start, phi, omega, tau in _random_states(arm, rng, 1500):
        for k in range(2):
            ref = check_one(*start[k], phi[k], omega[k], tau, arm.limits[k], 0.0)
            assert cn.quartic_flags(*start[k], phi[k], omega[k], tau, L[k], 0.0) == ref
            flags.add(ref)
    assert {0, 1, 2, 4} <= flags          # passing and each single flag occurred


def test_stop_code_equals_scalar_reason(arm):
    rng = np.random.default_rng(RNG_SEED + 1)
    limits = StopLimits.of(arm)
    L = _limits_array(limits.joints)
    codes = set()
    for _ in range(3000):
        k = int(rng.integers(2))
        lim, (lo, hi) = limits.joints[k], limits.ranges[k]
        theta = rng.uniform(lo - 0.1, hi + 0.1)
        omega = rng.uniform(lim.velocity[0] * 1.1, lim.velocity[1] * 1.1)
        alpha = rng.uniform(lim.acceleration[0] * 1.2, lim.acceleration[1] * 1.2)
        A, J = magnitudes(lim)
        ref = scalar_reason(theta, omega, alpha, lim, (lo, hi))[0]
        assert cn.stop_code(theta, omega, alpha, A, J, L[k], lo, hi) == ref
        codes.add(ref)
    assert codes == {0, 1, 2, 3}
    A, J = magnitudes(limits.joints[0])
    assert cn.stop_code(math.nan, 0.0, 0.0, A, J, L[0], *limits.ranges[0]) == 4


def _reference_stage(arm, limits, start, phi, omega, tau, with_choice=True):
    """The stage of `_plan_from`'s Python checks that fails first (0: none); without the
    choice's stop test (stage 1) when `with_choice` is False."""
    starts = [StartState(*map(float, start[k])) for k in range(2)]
    plan_limits = arm.limits
    for k in (1, 0) if with_choice else ():   # stoppable_choice's test of the choice
        a = _alpha_star(starts[k], tau, phi[k], omega[k])
        if scalar_reason(phi[k], omega[k], a, limits.joints[k], limits.ranges[k])[0]:
            return 1
    joints = []
    for k in range(2):
        traj = _quartic_one(QuarticGenerator(), starts[k], Terminal(phi[k], omega[k]), tau,
                            plan_limits[k])
        if not bool(traj.ok):
            return 2 + k
        joints.append(traj)
    stop = check_stop(limits, joints, tau)
    if stop.ok:
        return 0
    return 4 if stop.reason.name == "NO_STOP" else 5


def _verdict_limits(arm):
    """The stop limits and `verdict`'s limit arrays: the plan's and the stop's (2, 6), the
    stop ranges (2, 2), the stop's (A, J) per joint."""
    limits = StopLimits.of(arm)
    return limits, (_limits_array(arm.limits), _limits_array(limits.joints),
                    np.array(limits.ranges),
                    np.array([magnitudes(lim) for lim in limits.joints]))


def _near_rest(rng, n, reach, omega, tau):
    """n swings from rest at uniform angles to ends within ±reach of the start [rad], at
    uniform ω in ±omega [rad/s], over τ uniform in tau [s]."""
    out = []
    for _ in range(n):
        start = np.array([[rng.uniform(0.0, 1.0), 0.0, 0.0], [rng.uniform(0.5, 2.0), 0.0, 0.0]])
        phi = start[:, 0] + rng.uniform(-reach, reach, 2)
        out.append((start, phi, rng.uniform(-omega, omega, 2), rng.uniform(*tau)))
    return out


def test_verdict_equals_the_python_checks(arm):
    rng = np.random.default_rng(RNG_SEED + 2)
    limits, (plan_L, stop_L, ranges, AJ) = _verdict_limits(arm)
    stages = {}
    states = _random_states(arm, rng, 3000)
    # states that pass: a joint's end near its start, slow, over a long swing
    states += _near_rest(rng, 600, 0.2, 2.0, (0.2, 0.6))
    for start, phi, omega, tau in states:
        ref = _reference_stage(arm, limits, start, phi, omega, tau)
        got, coef = cn.verdict(start, phi, omega, tau, plan_L, stop_L, ranges, AJ, 0.0)
        assert got == ref, (start, phi, omega, tau)
        stages[ref] = stages.get(ref, 0) + 1
        if ref != 1:
            assert cn.verdict(start, phi, omega, tau, plan_L, stop_L, ranges, AJ, 0.0,
                              with_choice=False)[0] == ref
        if ref in (0, 4, 5):                 # the coefficients: `coefficients`', bit for bit
            for k in range(2):
                want = coefficients(StartState(*map(float, start[k])),
                                    Terminal(float(phi[k]), float(omega[k])), float(tau))
                assert np.array_equal(coef[k], want), (k, coef[k], want)
    assert set(stages) >= {0, 1, 2, 3}, stages


def test_verdict_without_the_choice_reaches_the_stop_and_jerk_stages(arm):
    """Without stage 1 the stop from the sampled end (4) and the swing's jerk (5) decide
    states that stage 1 would have refused: every stage of `verdict(with_choice=False)`
    equals the Python checks', and 4 and 5 both occur."""
    rng = np.random.default_rng(RNG_SEED + 3)
    limits, (plan_L, stop_L, ranges, AJ) = _verdict_limits(arm)
    stages = {}
    states = _random_states(arm, rng, 3000)
    # short swings from rest to nearby slow ends: within Ψ by (61)-(64), beyond the jerk
    states += _near_rest(rng, 1500, 0.05, 1.5, (0.02, 0.15))
    for start, phi, omega, tau in states:
        ref = _reference_stage(arm, limits, start, phi, omega, tau, with_choice=False)
        got = cn.verdict(start, phi, omega, tau, plan_L, stop_L, ranges, AJ, 0.0,
                         with_choice=False)[0]
        assert got == ref, (start, phi, omega, tau)
        stages[ref] = stages.get(ref, 0) + 1
    assert {4, 5} <= set(stages), stages


def _flight_plans(pl, name, point, omega, frames=8):
    """The results of `frames` replanned camera frames of one throw from t0 = 0.2 s."""
    loop = Replanner(pl, (0.0, 1.6))
    out = []
    for i in range(frames):
        t0 = 0.2 + i / 142.0
        out.append(loop.cycle(true_state(name, t0, omega=omega, batting_point=point), t0))
    return out


def _same(a, b) -> None:
    assert type(a) is type(b)
    if not isinstance(a, Plan):
        assert (a.reason, a.detail, a.tries) == (b.reason, b.detail, b.tries)
        return
    for field in ("t_star", "phi", "omega", "velocity_after", "spin_after",
                  "predicted_crossing", "crossing_time", "region_area", "tries", "side"):
        assert np.array_equal(getattr(a, field), getattr(b, field)), field
    for ja, jb in zip(a.trajectory.joints, b.trajectory.joints, strict=True):
        assert np.array_equal(ja.coefficients, jb.coefficients)
        assert np.array_equal(ja.ok, jb.ok) and np.array_equal(ja.reason, jb.reason)


@pytest.mark.parametrize("mode", ["paper", "region"])
@pytest.mark.parametrize("scenario", SCENARIOS, ids=[s[0] for s in SCENARIOS])
def test_fast_path_plans_equal_the_python_path(arm, scenario, mode):
    name, target, x, point, omega = scenario
    fast = planner(arm, name, target, x, mode=mode)
    slow = planner(arm, name, target, x, mode=mode)
    slow._fast_checks = False
    assert fast._fast_checks
    a = _flight_plans(fast, name, point, omega)
    b = _flight_plans(slow, name, point, omega)
    assert any(isinstance(r, Plan) for r in a)
    for ra, rb in zip(a, b, strict=True):
        _same(ra, rb)


def test_fast_path_off_for_other_generators_and_torque(arm):
    assert not planner(arm, torque_check=True)._fast_checks
    assert not planner(arm, generator="ruckig")._fast_checks
    pl = planner(arm)
    assert pl._fast_checks and pl.plan(true_state("pingpong", 0.2), at_rest(0.2), 0.2).found
