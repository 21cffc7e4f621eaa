"""What the bridge says about itself and how it starts and stops, over real UDP and Zenoh on
loopback: the status it publishes (rate, counters, command age, reply latency from the
kernel's receipt), its refusals word for word, its failure counting, its threads and ports."""

import math
import socket
import threading
import time

import numpy as np
import pytest

import robot.link.bridge
from robot.cell import load_cell
from robot.errors import LinkConfigError
from robot.link.messages import BridgeStatus, decode
from robot.link.zenoh_session import open_session
from tests.robot.link.bridge_support import (
    Listener,
    Publisher,
    at_rest,
    controller,
    exchange,
    make_bridge,
    robot_message,
    wait_until,
)


def test_the_status_is_published_at_its_rate_with_no_controller(bridge):
    """status_hz = 10: about ten a second, with no datagram to wake the EGM thread."""
    assert bridge.config.bridge.status_hz == 10.0
    with Listener(bridge, bridge.keys.bridge_status) as listener:
        time.sleep(0.3)
        first = len(listener.samples)
        time.sleep(1.5)
        published = len(listener.samples) - first
    assert 12 <= published <= 18
    status = decode(BridgeStatus, listener.samples[-1])
    assert status.state == "waiting" and status.command_age_ms == -1.0


def test_the_status_counts_commands_taken_lost_late_and_refused(bridge):
    """Commands #1, #2 and #4 at rest (#3 lost on the way), then #3 (late), then #5 beyond a
    joint limit (refused): the status, computed and published, says so, with the age of the
    newest command taken."""
    cell = load_cell()
    beyond = cell.neutral.copy()
    beyond[1] = 1000.0
    with Listener(bridge, bridge.keys.bridge_status) as listener, Publisher(bridge) as publisher:
        time.sleep(0.2)
        for seq in (1, 2, 4, 3):
            publisher.put(at_rest(cell.neutral, seq * 0.016), seq=seq)
            time.sleep(0.02)
        publisher.put(at_rest(beyond, 5 * 0.016), seq=5)
        assert wait_until(lambda: bridge.counts["commands_refused"] == 1)
        last_taken = time.monotonic() - 0.04  # #3 and #5 came after it, 20 ms apart
        time.sleep(0.3)
        status = bridge.status()
        age = (time.monotonic() - last_taken) * 1000
        time.sleep(0.25)
        published = decode(BridgeStatus, listener.samples[-1])
    for s in (status, published):
        assert (s.commands, s.commands_lost, s.commands_late, s.commands_refused) == (3, 1, 1, 1)
    assert age - 60 <= status.command_age_ms <= age + 30
    assert published.command_age_ms > status.command_age_ms
    assert status.fault == "" and status.internal_errors == 0


def test_the_reply_latency_starts_at_the_kernels_receipt(bridge):
    """The EGM thread is held up 30 ms before it reads each datagram: the latency it reports
    counts that time (it runs from the kernel's timestamp on the datagram, not from when the
    bridge read it), in its histogram and in its status [us]."""
    real = bridge._drain

    def slow(sock, channel, limit=None):
        time.sleep(0.03)
        return real(sock, channel, limit)

    bridge._drain = slow
    feedback = load_cell().neutral
    with controller() as sock:
        for n in range(1, 6):
            assert exchange(sock, bridge, robot_message(n, feedback)) is not None
            # Let the EGM thread leave the read loop of this datagram first: a datagram
            # already queued when it reads again is read without the hold-up.
            time.sleep(0.02)
    time.sleep(0.05)
    p50, p99, worst = bridge.latency.summary()
    assert bridge.latency.total == 5
    assert 0.03 <= p50 <= p99 <= 0.05 and 0.03 <= worst < 0.1  # 5 us bins up to 50 ms
    status = bridge.status()
    assert status.reply_p50_us == pytest.approx(p50 * 1e6)
    assert status.reply_p99_us == pytest.approx(p99 * 1e6)
    assert status.reply_max_us == pytest.approx(worst * 1e6)


def test_refusals_name_the_command_and_the_reason(bridge):
    """From a publisher without a name: a command that cannot be decoded, one with a
    non-finite setpoint (#2) and one beyond a limit: each refused and recorded with why; a refused
    command's number is taken (the next is not a loss)."""
    cell = load_cell()
    nan = cell.neutral.copy()
    nan[3] = math.nan
    beyond = cell.neutral.copy()
    beyond[1] = 1000.0
    with Publisher(bridge, source="") as anonymous:
        time.sleep(0.2)
        anonymous.put_bytes(b"\xff\x01 not a joint command")
        anonymous.put(at_rest(cell.neutral, 0.016), seq=1)
        anonymous.put(at_rest(nan, 0.032), seq=2)
        anonymous.put(at_rest(cell.neutral, 0.048), seq=3)
        assert wait_until(lambda: bridge.player.counts["commands"] == 2)
        anonymous.put(at_rest(beyond, 0.064), seq=7)
        assert wait_until(lambda: bridge.counts["commands_refused"] == 3)
    refusals = [e for e in bridge.player.events if e.startswith("refused a joint command: ")]
    problem = bridge.player.guard.admits(
        np.repeat(beyond[None, :], 4, axis=0), np.zeros((4, 7)))
    assert refusals[0].startswith("refused a joint command: JointCommand: cannot decode")
    assert refusals[1] == "refused a joint command: JointCommand: non-finite setpoint"
    assert refusals[2] == f"refused a joint command: JointCommand #7 from ?: {problem}"
    assert bridge.player.counts["commands_lost"] == 0


def test_an_exception_on_the_egm_thread_names_what_it_was_serving(bridge):
    real = bridge.player.next

    def failing(*args, **kwargs):
        if bridge.counts["replies"] == 3:
            raise RuntimeError("deliberate failure")
        return real(*args, **kwargs)

    bridge.player.next = failing
    feedback = load_cell().neutral
    with controller() as sock:
        for n in range(1, 8):
            exchange(sock, bridge, robot_message(n, feedback))
    time.sleep(0.05)
    assert bridge.status().fault == (
        "internal error serving the controller: RuntimeError: deliberate failure")
    assert bridge.counts["internal_errors"] == 1


def test_failures_end_the_egm_thread_only_when_they_come_in_a_row(tmp_path, monkeypatch):
    """FAILURES_TO_END = 2: reads that fail every other time leave it serving (a good round
    between them starts the count again); two in a row end it, after exactly two, and say
    so."""
    monkeypatch.setattr(robot.link.bridge, "FAILURES_TO_END", 2)
    feedback = load_cell().neutral
    for pattern, ends in (("alternate", False), ("always", True)):
        bridge = make_bridge(tmp_path)
        real, calls = bridge._drain, []

        def drain(sock, channel, limit=None, real=real, calls=calls, pattern=pattern):
            calls.append(1)
            if pattern == "always" or len(calls) % 2:
                raise OSError("deliberate failure")
            return real(sock, channel, limit)

        bridge._drain = drain
        bridge.start()
        try:
            with controller() as sock:
                for n in range(1, 41):
                    sock.sendto(robot_message(n, feedback),
                                (bridge.config.egm.bridge_address, bridge.config.egm.bridge_port))
                    time.sleep(0.006)
            time.sleep(0.1)
            assert bridge.serving is not ends
            if ends:
                assert bridge.counts["internal_errors"] == 2
                assert bridge.status().fault.startswith("the EGM thread ended after 2 failures")
            else:
                assert bridge.counts["internal_errors"] >= 5
        finally:
            bridge.close()


def test_the_bridge_asks_for_realtime_priority_unless_in_lockstep(tmp_path, monkeypatch):
    calls = []
    monkeypatch.setattr(robot.link.bridge, "request_realtime", lambda *args: calls.append(args))
    for lockstep in (False, True):
        bridge = make_bridge(tmp_path, lockstep=lockstep)
        bridge.start()
        time.sleep(0.05)
        bridge.close()
    assert calls == [(bridge.config.bridge.realtime_priority, "bridge")]


def test_a_bridge_starts_and_closes_whole(tmp_path):
    """Closed before it starts and twice after: no error. While serving, its EGM thread is
    a daemon named egm-bridge; once closed the thread has ended, the ports are free again,
    and commands published to it are no longer taken."""
    bridge = make_bridge(tmp_path)
    assert not bridge.serving
    bridge.close()
    bridge = make_bridge(tmp_path)
    bridge.start()
    try:
        assert bridge.serving
        threads = [t for t in threading.enumerate() if t.name == "egm-bridge"]
        assert len(threads) == 1 and threads[0].daemon
    finally:
        bridge.close()
    assert not bridge.serving
    bridge.close()
    egm = bridge.config.egm
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind((egm.bridge_address, egm.bridge_port))
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", int(bridge.config.zenoh.listen[0].rsplit(":", 1)[1])))
    with pytest.raises(LinkConfigError, match="cannot open a Zenoh session"):
        open_session(bridge.config)  # nobody listens on the bridge's Zenoh port any more
