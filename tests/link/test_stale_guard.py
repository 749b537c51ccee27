"""The client never sends a stale plan: `ArmClient.send_planned` re-plans (and counts) a
segment whose t_a came too close while it was planned; over loopback a stream whose planner
stalls longer than its lead loses and reorders nothing."""

from __future__ import annotations

import time

import numpy as np
import pytest

import wambat.bench.link as bench
from tests.link.helpers import KEY, START, swing
from wambat.errors import InputError
from wambat.link.client import ArmClient
from wambat.link.protocol import Verdict
from wambat.link.server import ArmServer
from wambat.sim.link_backend import SimulatedWam

LEAD = 0.05       # [s] t_a ahead of the planning's start
MIN_LEAD = 0.03   # [s] the least t_a − arm clock a segment may leave with
STALL = 0.06      # [s] a planning stall longer than the lead


@pytest.fixture
def server(arm):
    with ArmServer(arm, SimulatedWam(arm, angle=START), KEY, watchdog=1.0) as srv:
        yield srv


def _planner(client: ArmClient, stalls: list[bool]):
    """plan(now): a small swing from the arm's rest at now + LEAD; sleeps STALL first while
    `stalls` says so (one entry used per call)."""
    rest = (np.array(client.sync().angle), np.zeros(2), np.zeros(2))

    def plan(now: float):
        if stalls and stalls.pop(0):
            time.sleep(STALL)
        return swing(rest, now + LEAD)
    return plan


def test_a_plan_gone_stale_is_replanned_from_the_clock_and_counted(server):
    with ArmClient(server.address, KEY) as client:
        sent = client.send_planned(_planner(client, [True, False]), MIN_LEAD)
        assert sent is not None
        sequence, segment = sent
        assert client.replanned_stale == 1 and client.skipped_stale == 0
        status = client.receive()
        assert status.verdict is Verdict.ACCEPTED and status.segment == sequence
        assert segment.t_a - status.arm_time >= MIN_LEAD - 0.02      # left with its margin


def test_a_cycle_whose_every_plan_is_stale_sends_nothing(server):
    with ArmClient(server.address, KEY) as client:
        plan = _planner(client, [True] * 3)
        sequence = client.sequence
        assert client.send_planned(plan, MIN_LEAD, attempts=3) is None
        assert client.replanned_stale == 3 and client.skipped_stale == 1
        assert client.sequence == sequence                         # nothing went out
    with server.lock:
        assert server.stats.accepted_segments == 0 and server.stats.refused_total == 0


@pytest.mark.parametrize(("min_lead", "attempts", "text"),
                         [(float("nan"), 3, "min_lead = nan"), (-0.01, 3, "min_lead = -0.01"),
                          (0.01, 0, "attempts = 0")])
def test_bad_guard_arguments_are_refused_naming_them(server, min_lead, attempts, text):
    with ArmClient(server.address, KEY) as client:
        with pytest.raises(InputError, match=text):
            client.send_planned(_planner(client, []), min_lead, attempts)


STREAM_LEAD = 0.25       # [s] the stream's lead: room for a loaded test machine
STREAM_MIN_LEAD = 0.15   # [s]
STREAM_STALL = 0.3       # [s] longer than the stream's lead


def test_a_stream_with_planning_stalls_loses_and_reorders_nothing(arm, monkeypatch):
    """2 s at 100 Hz over loopback; every 40th plan stalls STREAM_STALL (> the lead): the
    stale plans are re-planned and counted, every sent segment is accepted and runs in
    order."""
    calls = [0]
    plain = bench.SwingStream.next

    def stalling(self, now):
        calls[0] += 1
        if calls[0] % 40 == 0:
            time.sleep(STREAM_STALL)
        return plain(self, now)
    monkeypatch.setattr(bench.SwingStream, "next", stalling)
    with ArmServer(arm, SimulatedWam(arm, angle=bench.HOME), KEY, watchdog=1.0) as srv:
        with ArmClient(srv.address, KEY) as client:
            result = bench.stream(arm, client, 2.0, 100.0, lead=STREAM_LEAD,
                                  min_lead=STREAM_MIN_LEAD)
    assert result["replanned_stale"] >= 2
    assert result["refused"] == {} and result["lost"] == result["reordered"] == 0
    assert result["accepted"] == result["sent"] >= 80 and result["all_sent_ran_in_order"]
