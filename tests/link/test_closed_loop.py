"""A closed-loop throw streamed to the arm server on the simulated clock equals the same throw
with the arm side in process (issue 16): same plans accepted, same ticks, same strike, same
outcome, bit for bit. The server is started on 127.0.0.1 by the test and closed after it."""

from __future__ import annotations

import time

import numpy as np
import pytest

from tests.link.helpers import KEY
from wambat.errors import StateError
from wambat.link.client import ArmClient
from wambat.link.protocol import SimOp, SimRequest, Verdict
from wambat.link.server import ArmServer
from wambat.sim.arm import ArmTruth
from wambat.sim.closed_loop import EpisodeSettings, run_episode
from wambat.sim.link_backend import LocalArm, RemoteArm, SimulatedWam
from wambat.sim.throws import throw_generators

SEED, THROW = 0, 4          # a throw planned, accepted by the arm, struck and scored


def _episode(arm, arm_link):
    rng = throw_generators(SEED, THROW + 1)[THROW]
    return run_episode(EpisodeSettings(), SEED, THROW, rng, arm, arm_link=arm_link)


@pytest.fixture
def sim_server(arm):
    with ArmServer(arm, SimulatedWam(arm), KEY, clock="simulated") as srv:
        yield srv


def test_streamed_episode_equals_in_process(arm, sim_server):
    """Over loopback: the episode's record and its tick series equal the in-process run."""
    local = _episode(arm, LocalArm)
    with ArmClient(sim_server.address, KEY) as client:
        remote = _episode(arm, lambda a, truth, rest: RemoteArm(client, a, truth, rest))
    assert local.plans > 0 and local.strike is not None      # the comparison is about a swing
    assert remote.record() == local.record()
    for name in ("tick_t", "arm_angle", "arm_velocity", "ref_angle", "ref_velocity", "torque"):
        assert np.array_equal(getattr(remote.series, name), getattr(local.series, name)), name
    stats = sim_server.stats
    assert stats.accepted_segments == local.plans             # each plan went through the link
    assert stats.ticks == len(local.series.tick_t)            # each tick was the client's
    assert sum(n for k, n in local.no_plans.items() if k.startswith("ARM_")) == \
        sum(stats.refused.values())                            # and each refusal was the arm's


def test_server_arm_is_the_episodes_true_arm(arm, sim_server):
    """RESET gives the server's simulated arm the episode's perturbed masses and friction."""
    truth = ArmTruth((1.1, 0.9), (1.2, 0.8), (0.13, 0.035), (0.7, 0.25))
    with ArmClient(sim_server.address, KEY) as client:
        RemoteArm(client, arm, truth, np.array([0.3, 1.5]))
    sim = sim_server.backend.sim
    assert sim.truth == truth
    assert np.array_equal(sim.angle, [0.3, 1.5])


def test_simulated_clock_refuses_what_does_not_fit(arm, sim_server):
    """A tick off the clock, a probe before any tick, a bad reset: refused, nothing moves."""
    with ArmClient(sim_server.address, KEY) as client:
        assert client.simulate(SimRequest(SimOp.TICK, (0.5,))).verdict is Verdict.BAD_REQUEST
        assert client.simulate(SimRequest(SimOp.PROBE, (0.0,))).verdict is Verdict.BAD_REQUEST
        bad = client.simulate(SimRequest(SimOp.RESET, (0.0, 1.6, -1.0, 1, 1, 1, 0, 0, 0, 0)))
        assert bad.verdict is Verdict.BAD_REQUEST
        ok = client.simulate(SimRequest(SimOp.TICK, (0.0,)))
        assert ok.verdict is Verdict.ACCEPTED and ok.t == pytest.approx(0.002)
    assert sim_server.stats.refused[Verdict.BAD_REQUEST] == 3


def test_wall_clock_server_refuses_simulation_requests(arm):
    """A server on the wall clock answers a TICK with NOT_SIMULATED (the real-WAM path)."""
    with ArmServer(arm, SimulatedWam(arm), KEY) as srv, ArmClient(srv.address, KEY) as client:
        with pytest.raises(StateError, match="NOT_SIMULATED"):
            client.simulate(SimRequest(SimOp.TICK, (0.0,)))
        assert srv.stats.refused[Verdict.NOT_SIMULATED] == 1


def test_client_gone_mid_swing_on_the_simulated_clock_stops_the_arm(arm, sim_server):
    """A disconnect mid-swing: the arm's plan is replaced by a checked stop from its next
    tick, which ends sooner than the swing's own follow-through."""
    from tests.link.helpers import START, swing

    rest = (START, np.zeros(2), np.zeros(2))
    segment = swing(rest, 0.01)
    with ArmClient(sim_server.address, KEY) as client:
        RemoteArm(client, arm, ArmTruth(), START)
        assert client.request(segment).verdict is Verdict.ACCEPTED
        for k in range(100):                                  # 0.2 s into the swing
            assert client.simulate(SimRequest(SimOp.TICK, (k * 0.002,))).verdict is \
                Verdict.ACCEPTED
    deadline = time.monotonic() + 5.0
    while sim_server.stats.disconnects < 1 and time.monotonic() < deadline:
        time.sleep(0.01)
    assert sim_server.stats.watchdog_stops == 1
    ex = sim_server.simulated.executor
    assert ex.end < segment.motion().end
    assert not ex.moving(ex.end)


def test_fuzzed_simulation_requests_never_stop_the_server(arm, sim_server):
    """2000 simulation requests with random ops and arguments (NaN, infinities, huge and tiny
    numbers, times near and off the clock): each answered, no fault, and the server then
    runs a clean reset and tick."""
    rng = np.random.default_rng(11)
    specials = np.array([np.nan, np.inf, -np.inf, 1e300, -1e300, 1e-300, 0.0, -0.0])
    answered = 0
    with ArmClient(sim_server.address, KEY) as client:
        for i in range(2000):
            op = SimOp(int(rng.integers(1, 5)))
            args = rng.normal(0.0, 2.0, 10)
            mask = rng.random(10) < 0.2
            args[mask] = rng.choice(specials, int(mask.sum()))
            if op is SimOp.TICK and i % 3 == 0:
                args[0] = sim_server.simulated.next_tick
            elif op in (SimOp.PROBE, SimOp.JUMP) and i % 3 == 0:
                edge = rng.choice([-0.002 - 5e-10, -0.002, -0.001, 0.0, 5e-10])  # the tick's
                args[0] = sim_server.simulated.next_tick + edge              # ends, and past
            client.simulate(SimRequest(op, tuple(args)))
            answered += 1
        assert answered == 2000 and sim_server.stats.faults == 0
        reset = client.simulate(SimRequest(SimOp.RESET, (0.0, 1.6, 1, 1, 1, 1, 0.1, 0.03, 0.7,
                                                         0.2)))
        tick = client.simulate(SimRequest(SimOp.TICK, (0.0,)))
    assert reset.verdict is Verdict.ACCEPTED and tick.verdict is Verdict.ACCEPTED
    assert np.all(np.isfinite(tick.angle))
