"""With every noise source off and exact coefficients, a plan's predicted outcome and the
simulated one agree (issue 14), through the full closed loop with the project's planner.

`NoiseModel.off()`: the true world is the planner's (Table 2's e_d, e_m, e, μ; the URDF arm
with the drives' armature and no friction; no camera noise, latency, jitter or spin decay).
The planner runs with the arm-inclusive W (`inertia="arm"`), the impact the simulator
resolves (the paper's W of (57), an immovable bat, differs from the world by design: 29 mm at
the board on the first ball throw, docs/simulator.md).

What is compared: the last plan's predicted crossing q at x = d_x (rk4 from the plan's v_o⁺)
and the simulated object's crossing there. Between them lie the estimate (the EKF on
noise-free frames), the tracking (500 Hz PD + inverse dynamics, sample and hold), the
contact search (to a 10 µm gap) and the predictor, whose own measured error is at most
3.8 µm over a flight (rk4 against the reference integration of (35) over 0.8 s, 300 random
launches per object: docs/flight.md, `tests/model/flight/test_flight.py`). Measured on
these throws (docs/simulator.md, "The arm and its tracking"): crossings 0.02–0.33 mm apart;
the estimate's own error (the plan's object at t* against the true one at the contact)
below 1 µm; the contact within 2 µs of t*; the joints within 0.007 mrad and 0.14 mrad/s of
the plan at the strike. What separates the 0.02–0.33 mm from the predictor's few µm is the
strike itself: the sample-and-hold tracking's residual bat velocity and the contact search's
10 µm gap (square seed 0 throw 5: 0.14 mm of its 0.33 mm from the contact point, the rest
from the bat's velocity, over its spinning flight to x = 3.29 m). Asserted: crossings within
1 mm (the defects fixed in sim/tracking.py gave 5–9 mm), the estimate within 20 µm, the
joints within 0.05 mrad and 1 mrad/s.

Throws: fixed seeded throws that the planner strikes (a throw it cannot plan for says so).
Square seed 0 throw 5 (the 0.33 mm above) is no longer planned since the planner's stop
constraint (NO_STOP in 47 cycles): square seed 0 throw 1 stands in for it (0.047 mm apart,
a hit, measured at b00d283).
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from wambat.sim.closed_loop import EpisodeSettings, default_planner, run_episode
from wambat.sim.noise import NoiseModel
from wambat.sim.throws import throw_generators

CROSSING_TOLERANCE = 1e-3     # [m] predicted vs simulated crossing at x = d_x
ESTIMATE_TOLERANCE = 2e-5     # [m] the plan's object at t* vs the true one at the contact
TRACKING_TOLERANCE = 5e-5     # [rad] planned vs actual joint angles at the strike
VELOCITY_TOLERANCE = 1e-3     # [rad/s] planned vs actual joint velocities at the strike

# (object, target, campaign seed, throw index): throws of `wambat campaign --seed S` struck
# with every noise source off
THROWS = [("pingpong", "board", 0, 1), ("pingpong", "board", 0, 2),
          ("dumbbell", "pins", 0, 2), ("dumbbell", "pins", 0, 7),
          ("square", "net", 3, 7), ("square", "net", 0, 1)]


class _Recording:
    """The project's planner (arm-inclusive W), keeping every plan it returns."""

    def __init__(self, arm, obj, target):
        self.planner = default_planner(arm, obj, target, inertia="arm")
        self.plans: list = []

    def plan(self, estimate, arm_state, t0):
        result = self.planner.plan(estimate, arm_state, t0)
        if getattr(result, "found", False):
            self.plans.append(result)
        return result


@pytest.mark.parametrize(("obj", "target", "seed", "index"), THROWS,
                         ids=[f"{o}-{s}-{k}" for o, _, s, k in THROWS])
def test_noise_off_prediction_and_simulation_agree(arm, obj, target, seed, index):
    made: list[_Recording] = []

    def factory(arm_, obj_, d):
        made.append(_Recording(arm_, obj_, d))
        return made[-1]

    # the throws were chosen as struck from the probe rule's rest pose (the start does not
    # enter what is compared: the plan's predicted outcome against the simulated one)
    settings = EpisodeSettings(object_name=obj, target_name=target, noise=NoiseModel.off(),
                               record_series=False, rest="probe")
    rng = throw_generators(seed, index + 1)[index]
    ep = run_episode(settings, seed, index, rng, arm, functools.partial(factory))
    assert ep.strike is not None and ep.planned_crossing is not None, (
        f"{obj} throw {index} of seed {seed} was not struck ({ep.failure}, no plans "
        f"{ep.no_plans}): choose a throw the planner strikes")
    assert ep.simulated_crossing is not None and ep.second_contact is None
    plan = made[0].plans[-1]
    np.testing.assert_allclose(plan.predicted_crossing, ep.planned_crossing)

    # the estimate's own error: the plan's object at t* against the true one at the contact
    before = ep.strike.object_before
    dt = ep.strike.time - plan.t_star
    assert abs(dt) < 5e-5, f"contact {1e3 * dt:.3f} ms from t*"
    predicted = plan.object_at_t_star.position + plan.object_at_t_star.velocity * dt
    assert np.linalg.norm(np.asarray(before.position) - predicted) < ESTIMATE_TOLERANCE

    track = ep.strike_tracking
    assert np.max(np.abs(np.subtract(track["planned_angle"], track["actual_angle"]))) \
        < TRACKING_TOLERANCE
    assert np.max(np.abs(np.subtract(track["planned_velocity"], track["actual_velocity"]))) \
        < VELOCITY_TOLERANCE
    gap = np.linalg.norm(np.subtract(ep.planned_crossing, ep.simulated_crossing))
    assert gap < CROSSING_TOLERANCE, f"predicted {ep.planned_crossing}, simulated " \
                                     f"{ep.simulated_crossing}: {1e3 * gap:.2f} mm apart"
