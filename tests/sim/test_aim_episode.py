"""The closed loop's `aim_fraction` (`EpisodeSettings`): which planners a throw builds, and
that a fallback is asked only after the centre's `NoPlan(NO_TASK)`."""

from __future__ import annotations

import numpy as np
import pytest

from wambat.config import load_experiments
from wambat.errors import InputError
from wambat.planning.types import NoPlan, Reason
from wambat.sim.closed_loop import EpisodeSettings, run_episode


class _Recorder:
    """A planner stand-in: the centre says NO_TASK once converged, a fallback NO_POSE."""

    log: list = []

    def __init__(self, arm, obj, target):
        self.target = np.asarray(target, dtype=float)
        self.config = None
        self.centre = not _Recorder.log or np.array_equal(self.target, _Recorder.log[0][0])
        _Recorder.log.append((self.target, []))
        self.calls = _Recorder.log[-1][1]

    def plan(self, estimate, arm_state, t0):
        self.calls.append(t0)
        if not getattr(estimate, "converged", False):
            return NoPlan(t0, Reason.NOT_CONVERGED)
        return NoPlan(t0, Reason.NO_TASK if self.centre else Reason.NO_POSE)


def _episode(arm, fraction):
    _Recorder.log = []
    settings = EpisodeSettings("dumbbell", "pins", aim_fraction=fraction, record_series=False,
                               flight_time=0.6)
    return run_episode(settings, 14, 0, np.random.default_rng(3), arm, _Recorder)


def test_aim_fraction_builds_the_fallbacks_and_asks_them_after_no_task_only(arm):
    ep = _episode(arm, 0.5)
    (d, centre), (up, first), (down, second) = _Recorder.log
    half = 0.5 * float(load_experiments().targets["pins"].size["height"])
    assert np.allclose(up, d + [0.0, 0.5 * half]) and np.allclose(down, d - [0.0, 0.5 * half])
    assert ep.no_plans["NO_TASK"] > 0
    assert len(first) == len(second) == ep.no_plans["NO_TASK"]   # one each per NO_TASK cycle
    assert len(centre) == ep.no_plans["NO_TASK"] + ep.no_plans["NOT_CONVERGED"]
    assert set(first) < set(centre) and first == second


def test_aim_fraction_off_builds_the_centre_alone_and_bad_values_are_named(arm):
    ep = _episode(arm, 0.0)
    assert len(_Recorder.log) == 1 and ep.no_plans["NO_TASK"] == len(_Recorder.log[0][1]) - \
        ep.no_plans["NOT_CONVERGED"]
    for bad in (-0.5, 1.5, float("nan")):
        with pytest.raises(InputError, match="aim_fraction"):
            EpisodeSettings(aim_fraction=bad)


@pytest.mark.parametrize("value", ["-0.1", "1.5", "nan", "half"])
def test_campaign_refuses_a_bad_aim_fraction_naming_the_option(value, capsys):
    from wambat.cli import main

    assert main(["campaign", "--throws", "1", "--aim-fraction", value]) == 2
    assert "--aim-fraction" in capsys.readouterr().err
