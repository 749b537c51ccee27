"""The arm server over loopback: fuzzing, replays, wrong keys, a killed client, streaming.

Every test starts its own server on 127.0.0.1 (a free port) and closes it; loops are bounded.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from tests.link.helpers import KEY, START, swing
from wambat.bench.link import AWAY, HOME, stream
from wambat.link.client import ArmClient
from wambat.link.protocol import (
    SIZES,
    Heartbeat,
    Kind,
    Status,
    Verdict,
    decode,
    encode,
)
from wambat.link.server import ArmServer
from wambat.sim.link_backend import SimulatedWam

FUZZ_MESSAGES = 10_000
BATCH = 50                    # messages sent before their answers are read
REPLY = SIZES[Kind.STATUS]
STREAM_LEAD = 0.25            # [s] t_a ahead of the send: room for a loaded test machine


@pytest.fixture
def server(arm):
    with ArmServer(arm, SimulatedWam(arm, angle=START), KEY) as srv:
        yield srv


def _connect(address) -> socket.socket:
    sock = socket.create_connection(address, timeout=2.0)
    sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    return sock


def _read_statuses(sock: socket.socket, n: int) -> list[Status]:
    """n statuses, or fewer if the server closes the connection."""
    data = bytearray()
    while len(data) < n * REPLY:
        chunk = sock.recv(65536)
        if not chunk:
            break
        data += chunk
    return [decode(KEY, bytes(data[i:i + REPLY])).content
            for i in range(0, len(data) - REPLY + 1, REPLY)]


def _mutants(rng, valid: list[bytes], other_key_message: bytes) -> list[bytes]:
    """A batch of messages that keep the framing but must all be refused."""
    out = []
    for _ in range(BATCH):
        data = bytearray(valid[rng.integers(len(valid))])
        kind = rng.integers(4)
        if kind == 0:                                          # flip bits after the header
            for p in rng.choice(np.arange(80, len(data) * 8), int(rng.integers(1, 4)),
                                replace=False):
                data[p // 8] ^= 1 << (p % 8)
        elif kind == 1:                                        # rewrite the tag
            data[-32:] = rng.bytes(32)
        elif kind == 2:                                        # change the sequence only
            data[6:10] = int(rng.integers(2**31, 2**32)).to_bytes(4, "little")
        else:
            data = bytearray(other_key_message)                # signed with another key
        out.append(bytes(data))
    return out


def test_ten_thousand_fuzzed_messages_none_executed_server_answers(server, arm):
    """10⁴ altered, foreign-key, replayed, out-of-limit and badly framed messages: every one
    refused and counted, none executed (the arm still holds its start pose), and afterwards
    the server answers a heartbeat and accepts a valid segment."""
    rng = np.random.default_rng(42)
    rest = (START, np.zeros(2), np.zeros(2))
    bad_swing = swing(rest, 10.0, speed=(3.0, 2.5))
    valid = [encode(KEY, 1, bad_swing), encode(KEY, 1, Heartbeat(0.0))]
    foreign = encode(b"not-the-key-0123456789", 10**6, Heartbeat(0.0))
    sock = _connect(server.address)
    sock.sendall(encode(KEY, 1, Heartbeat(1.0)))                       # the one accepted
    assert _read_statuses(sock, 1)[0].verdict is Verdict.ACCEPTED
    sent = 0
    while sent < FUZZ_MESSAGES:
        kind = (sent // BATCH) % 10
        if kind < 7:                                           # tag failures, same connection
            batch = _mutants(rng, valid, foreign)
        elif kind == 7:                                        # replays of one heartbeat
            batch = [encode(KEY, 1, Heartbeat(1.0))] * BATCH
        elif kind == 8:                                        # authentic, out of limits/time
            seq, t_a = 100 + sent, server.arm_time() + 0.5
            fast = swing(rest, t_a, speed=(1.7, 2.5))          # continuous, too fast
            batch = [encode(KEY, seq + i, fast if i % 2 else swing(rest, 0.0))  # or too late
                     for i in range(BATCH)]
        else:                                                  # framing errors: one per connection
            batch = []
            for i in range(BATCH):
                data = bytearray(valid[0])
                choice = i % 4
                if choice == 0:
                    data[0:2] = b"XX"
                elif choice == 1:
                    data[4:6] = (60_000).to_bytes(2, "little")
                elif choice == 2:
                    data[2] = 9
                else:
                    data = data[: int(rng.integers(1, len(data)))]   # truncated, then closed
                sock.sendall(bytes(data))
                if choice == 3:
                    sock.shutdown(socket.SHUT_WR)
                answers = _read_statuses(sock, 1)
                assert all(a.verdict is not Verdict.ACCEPTED for a in answers)
                sock.close()
                sock = _connect(server.address)
                sent += 1
            continue
        sock.sendall(b"".join(batch))
        answers = _read_statuses(sock, len(batch))
        assert len(answers) == len(batch)
        assert all(a.verdict is not Verdict.ACCEPTED for a in answers)
        sent += len(batch)
    sock.close()
    time.sleep(0.1)
    with server.lock:
        stats = server.stats
        assert stats.accepted_segments == 0 and stats.refused_total >= FUZZ_MESSAGES
        assert {Verdict.BAD_TAG, Verdict.REPLAY, Verdict.BAD_FRAME, Verdict.OVERSIZED,
                Verdict.TRUNCATED, Verdict.VELOCITY, Verdict.BAD_TIMING} <= set(stats.refused)
        reference = server.executor.reference(server.arm_time())
    assert np.array_equal(reference[0], START) and not np.any(reference[1])
    history = server.backend.history()
    assert np.all(history["ref_angle"] == START)                       # nothing ever ran
    with ArmClient(server.address, KEY) as client:                     # still answering
        t_a = client.arm_time() + 0.05
        status = client.request(swing(server.executor.reference(t_a), t_a))
        assert status.verdict is Verdict.ACCEPTED


def test_replayed_segment_runs_once(server):
    with ArmClient(server.address, KEY) as client:
        t_a = client.arm_time() + 0.05
        segment = swing(server.executor.reference(t_a), t_a)
        message = encode(KEY, client.sequence + 1, segment)
        client.sequence += 1
        client.sock.sendall(message)
        assert client.receive().verdict is Verdict.ACCEPTED
        client.sock.sendall(message)
        assert client.receive().verdict is Verdict.REPLAY
    with server.lock:
        assert server.stats.accepted_segments == 1
        assert server.stats.refused[Verdict.REPLAY] == 1


def test_the_arm_answers_nothing_to_a_wrong_key_but_refusals(server):
    with ArmClient(server.address, KEY) as client:
        client.sock.sendall(encode(b"wrong-key-0123456789ab", 99, Heartbeat(0.0)))
        assert client.receive().verdict is Verdict.BAD_TAG
    with pytest.raises(Exception, match="refused"):
        ArmClient(server.address, b"wrong-key-0123456789ab")   # its answers fail the tag


CLIENT = """
import sys, time
import numpy as np
sys.path.insert(0, {root!r})
from tests.link.helpers import KEY, swing
from wambat.link.client import ArmClient
with ArmClient(("127.0.0.1", {port}), KEY) as client:
    t_a = client.arm_time() + 0.05
    status = client.sync()
    seg = swing((np.array(status.angle), np.zeros(2), np.zeros(2)), t_a, speed=(1.0, 3.0),
                tau=0.35, follow=0.45)
    assert client.request(seg).verdict.name == "ACCEPTED"
    print(repr(t_a), flush=True)
    for _ in range(500):                      # heartbeats until killed (bounded: 10 s)
        client.request(__import__("wambat.link.protocol").link.protocol.Heartbeat(0.0))
        time.sleep(0.02)
"""


def test_client_killed_mid_swing_arm_comes_to_rest_within_limits(arm):
    """The disconnect (not a stall: the watchdog's stall time is 1 s here) stops the arm."""
    with ArmServer(arm, SimulatedWam(arm, angle=START), KEY, watchdog=1.0) as server:
        _kill_mid_swing(server)


def _kill_mid_swing(server: ArmServer) -> None:
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    proc = subprocess.Popen([sys.executable, "-c", CLIENT.format(root=root,
                                                                 port=server.address[1])],
                            stdout=subprocess.PIPE, text=True)
    try:
        t_a = float(proc.stdout.readline())
        deadline = time.monotonic() + 5.0
        while server.arm_time() < t_a + 0.3 and time.monotonic() < deadline:
            time.sleep(0.005)
        with server.lock:
            moving = np.abs(server.executor.reference(server.arm_time())[1])
        assert np.max(moving) > 0.5                                      # mid-swing
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=5.0)
    killed = server.arm_time()
    time.sleep(1.0)
    with server.lock:
        assert server.stats.disconnects >= 1 and server.stats.watchdog_stops >= 1
        limits = server.executor.limits
    h = server.backend.history()
    after = h["t"] > killed + 0.8
    assert np.max(np.abs(h["ref_velocity"][after])) == 0.0               # the reference rests
    assert np.max(np.abs(h["velocity"][after])) < 1e-2                   # and so does the arm
    for j, lim in enumerate(limits.joints):
        for angles in (h["ref_angle"][:, j], h["angle"][:, j]):
            assert lim.angle[0] <= angles.min() and angles.max() <= lim.angle[1]
        for speeds in (h["ref_velocity"][:, j], h["velocity"][:, j]):
            assert np.abs(speeds).max() <= lim.velocity[1]
        assert np.abs(h["ref_acceleration"][:, j]).max() <= lim.acceleration[1] + 1e-9
        assert np.abs(h["torque"][:, j]).max() <= lim.torque[1]


def test_two_seconds_of_real_time_streaming_lose_and_reorder_nothing(arm):
    """Over loopback in real time: a segment every 20 ms for 2 s, none refused, lost or
    reordered (the 60 s run is `wambat bench link --stream-seconds 60`)."""
    with ArmServer(arm, SimulatedWam(arm, angle=HOME), KEY, watchdog=1.0) as srv:
        with ArmClient(srv.address, KEY) as client:
            result = stream(arm, client, 2.0, 50.0, lead=STREAM_LEAD)
    assert result["sent"] >= 90
    assert result["refused"] == {} and result["lost"] == result["reordered"] == 0
    assert result["accepted"] == result["sent"]
    assert np.ptp(srv.backend.history()["ref_angle"][:, 1]) >= AWAY[1] - HOME[1] - 0.05


def test_a_second_client_is_turned_away_busy(server):
    with ArmClient(server.address, KEY) as first:
        other = _connect(server.address)
        answers = _read_statuses(other, 1)
        other.close()
        assert [a.verdict for a in answers] == [Verdict.BUSY]
        assert first.request(Heartbeat(0.0)).verdict is Verdict.ACCEPTED   # the first keeps it
    with server.lock:
        assert server.stats.refused[Verdict.BUSY] == 1


def test_a_client_may_connect_as_soon_as_the_previous_one_closed(server):
    for _ in range(5):
        with ArmClient(server.address, KEY) as client:
            assert client.request(Heartbeat(0.0)).verdict is Verdict.ACCEPTED
    with server.lock:
        assert server.stats.refused[Verdict.BUSY] == 0


def test_a_stalled_stream_stops_the_arm_after_the_watchdog_time(server):
    """Connected but silent after one long swing: 0.3 s later the arm decelerates to rest,
    well before the swing and its follow-through would have ended."""
    with ArmClient(server.address, KEY) as client:
        t_a = client.arm_time() + 0.05
        seg = swing(server.executor.reference(t_a), t_a, speed=(0.3, 0.8), tau=1.2)
        assert client.request(seg).verdict is Verdict.ACCEPTED
        last = server.arm_time()
        planned_end = seg.motion().end
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline:
            with server.lock:
                if server.stats.watchdog_stops:
                    break
            time.sleep(0.01)
        with server.lock:
            stops, end = server.stats.watchdog_stops, server.executor.end
            assert server.stats.disconnects == 0
        assert stops == 1 and server.arm_time() - last >= 0.3 - 0.01
        assert end < planned_end - 0.5
