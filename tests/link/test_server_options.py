"""The server's latency options: the step trace records every accepted segment's steps in
order; busy-polling and pinning serve the same segments; bad option values are refused
naming them."""

from __future__ import annotations

import os

import numpy as np
import pytest

from tests.link.helpers import KEY
from wambat.bench.link import AWAY, HOME, SwingStream, at_rest
from wambat.errors import InputError
from wambat.link.client import ArmClient
from wambat.link.protocol import Verdict
from wambat.link.server import ArmServer
from wambat.link.trace import Step
from wambat.sim.link_backend import SimulatedWam

SEGMENTS = 12


def _stream(server: ArmServer) -> list[int]:
    """SEGMENTS re-planned swings (the bench's planner stand-in, t_a 50 ms ahead), each
    replacing the last; their accepted sequences."""
    accepted = []
    with ArmClient(server.address, KEY) as client:
        planner = SwingStream(server.executor.arm, HOME, AWAY, motion=at_rest(client),
                              lead=0.05)
        for _ in range(SEGMENTS):
            segment = planner.next(client.arm_time())
            if client.request(segment).verdict is Verdict.ACCEPTED:
                planner.accepted(segment)
                accepted.append(client.sequence)
    return accepted


def _server(arm, **options) -> ArmServer:
    return ArmServer(arm, SimulatedWam(arm, angle=HOME), KEY, **options)


@pytest.mark.parametrize("options", [{"trace": 100},
                                     {"trace": 100, "busy_poll": 0.002},
                                     {"trace": 100, "pin": (min(os.sched_getaffinity(0)),) * 2}])
def test_traced_steps_are_in_order_for_every_accepted_segment(arm, options):
    with _server(arm, **options) as server:
        accepted = _stream(server)
    rows = server.trace_rows()              # after close: the last ack's row is kept after it
    assert len(accepted) >= SEGMENTS - 2                      # a loaded machine may be late
    assert rows[:, 0].tolist() == accepted                    # one row per accepted segment
    steps = rows[:, 1:]
    assert np.all(np.diff(steps, axis=1) >= 0), steps         # WOKE <= RECEIVED <= ... <= ACKED
    assert np.all(steps[:, Step.ACKED] - steps[:, Step.WOKE] < 1e9)      # each within 1 s


def test_the_trace_is_off_by_default_and_bounded(arm):
    with _server(arm) as server:
        _stream(server)
    assert server.trace_rows().shape == (0, 1 + len(Step))
    with _server(arm, trace=3) as server:
        _stream(server)
    assert server.trace_rows().shape == (3, 1 + len(Step))


@pytest.mark.parametrize("options, name", [({"busy_poll": 1.0}, "busy_poll"),
                                           ({"busy_poll": -0.001}, "busy_poll"),
                                           ({"pin": (0, 99999)}, "pin"),
                                           ({"pin": (min(os.sched_getaffinity(0)),) * 2,
                                             "busy_poll": 0.002}, "both threads on CPU"),
                                           ({"method": "fast"}, "method"),
                                           ({"trace": -1}, "trace")])
def test_bad_options_are_refused_naming_them(arm, options, name):
    with pytest.raises(InputError, match=name):
        _server(arm, **options)


def test_the_deployed_server_busy_polls_on_the_wall_clock_only():
    """`wambat arm-server`'s default busy-poll: DEPLOYED_BUSY_POLL on the wall clock (a real
    arm server owns a core), none on the simulated clock; a given value is kept, 0 too."""
    from wambat.cli.arm_server import busy_poll
    from wambat.link.server import DEPLOYED_BUSY_POLL

    assert DEPLOYED_BUSY_POLL == 0.003
    assert busy_poll(None, "wall") == DEPLOYED_BUSY_POLL
    assert busy_poll(None, "simulated") == 0.0
    assert busy_poll(0.0, "wall") == 0.0 and busy_poll(0.001, "simulated") == 0.001
