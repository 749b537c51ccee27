"""The first plan's commitment gate (`wambat.sim.commit`): σ of the predicted angle against a
numerical reference, and when a plan may start the swing."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from tests.sim.test_closed_loop import _Blend
from wambat.errors import InputError
from wambat.model.flight.spin_decay import decayed_rotation
from wambat.sim.closed_loop import EpisodeSettings
from wambat.sim.commit import angle_sigma, may_commit


def _estimate(theta_sigma=0.01, omega=10.0, omega_sigma=0.3, rate=0.4, rate_sigma=0.2):
    return SimpleNamespace(theta=1.0, theta_sigma=theta_sigma, omega=omega,
                           omega_sigma=omega_sigma, decay_rate=rate, decay_rate_sigma=rate_sigma)


@pytest.mark.parametrize("rate", [0.0, 1e-9, 0.05, 0.4, 1.5])
@pytest.mark.parametrize("dt", [0.05, 0.3, 0.6])
def test_sigma_is_the_first_order_propagation_through_decayed_rotation(rate, dt):
    """σ* against central differences of `decayed_rotation` in (θ, ω, λ) (independent
    inputs): the same first-order propagation by another route."""
    e = _estimate(rate=rate)
    x = np.array([e.theta, e.omega, rate])
    sig = np.array([e.theta_sigma, e.omega_sigma, e.decay_rate_sigma])
    grad = []
    for k in range(3):
        h = np.zeros(3)
        h[k] = 1e-6
        up = decayed_rotation(*(x + h), dt)[0]
        down = decayed_rotation(*(x - h), dt)[0]
        grad.append((up - down) / 2e-6)
    reference = math.sqrt(float(np.sum((np.array(grad) * sig) ** 2)))
    assert angle_sigma(e, dt) == pytest.approx(reference, rel=1e-6)


def test_the_decay_term_dominates_early_and_grows_with_the_horizon():
    early = _estimate(rate=0.0, rate_sigma=0.6)     # λ unresolved (docs/estimation.md)
    assert angle_sigma(early, 0.5) == pytest.approx(math.hypot(
        0.01, 0.5 * 0.3, 10.0 * 0.125 * 0.6), rel=1e-9)
    assert angle_sigma(early, 0.5) > angle_sigma(early, 0.2) > angle_sigma(early, 0.0)
    assert angle_sigma(early, 0.0) == pytest.approx(0.01)


def test_may_commit():
    e = _estimate(rate_sigma=0.6)
    s = angle_sigma(e, 0.4)
    assert may_commit(e, 0.4, s * 1.01, True)
    assert not may_commit(e, 0.4, s * 0.99, True)
    assert may_commit(e, 0.4, s * 0.99, False)            # no tracked spin: never held
    assert may_commit(e, 0.4, math.inf, True)             # off
    assert may_commit(e, 0.4, s * 0.99, True, deadline=0.4)   # no time left to wait
    assert not may_commit(e, 0.4, s * 0.99, True, deadline=0.39)
    unknown = _estimate(rate_sigma=math.nan)
    assert not may_commit(unknown, 0.4, 1.0, True)
    assert may_commit(unknown, 0.4, math.inf, True)


@pytest.mark.parametrize("bad", [0.0, -0.1, math.nan])
def test_bad_commit_settings_are_refused_naming_them(bad):
    with pytest.raises(InputError, match="commit_sigma"):
        EpisodeSettings(commit_sigma=bad)
    if bad != 0.0:
        with pytest.raises(InputError, match="commit_deadline"):
            EpisodeSettings(commit_deadline=bad)


class _HoldingPlanner:
    """Test double: from the first converged estimate, every cycle 'finds' a plan that holds
    the arm where it is, batting 0.4 s later."""

    def __init__(self, arm, obj, target):
        pass

    def plan(self, estimate, arm_state, t0):
        if not estimate.converged:
            return SimpleNamespace(found=False, reason="WAITING")
        q = np.asarray(arm_state.angle, float)
        return SimpleNamespace(found=True, t_star=t0 + 0.4, predicted_crossing=np.zeros(2),
                               trajectory=_Blend(t0 + 3.25e-3, t0 + 0.4, q, q))


@pytest.mark.parametrize("name, target, limit, deadline, held", [
    ("square", "net", 1e-6, 0.0, True), ("square", "net", math.inf, 0.0, False),
    ("square", "net", 1e-6, 0.4, False), ("pingpong", "board", 1e-6, 0.0, False)])
def test_the_loop_holds_the_first_plan_back_while_the_angle_is_unsure(arm, name, target,
                                                                      limit, deadline, held):
    from wambat.sim.closed_loop import run_episode

    settings = EpisodeSettings(name, target, commit_sigma=limit, commit_deadline=deadline,
                               record_series=False)
    ep = run_episode(settings, 0, 0, np.random.default_rng(3), arm, _HoldingPlanner)
    if held:
        assert ep.plans == 0 and ep.no_plans.get("UNSURE_ANGLE", 0) > 0
    else:
        assert ep.plans > 0 and "UNSURE_ANGLE" not in ep.no_plans
