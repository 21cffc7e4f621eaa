"""The bridge's controller sessions over real UDP on loopback: which datagrams it answers,
when the controller's numbering means a new session, which it does not believe, and what it
makes of values it cannot use. A new session is observable in the reply: it starts from where
the controller now says the robot is, where the old session would have gone on from its own
reference."""

import time

import numpy as np
import pytest

import robot.link.egm_session
from robot.cell import load_cell
from robot.link.egm import parse_sensor
from robot.link.egm_session import SESSION_GAP, STALE_RUN
from robot.link.messages import JointState, decode
from tests.robot.link.bridge_support import (
    Listener,
    controller,
    exchange,
    make_bridge,
    robot_message,
)


def _feedbacks():
    """Three positions of the robot a cycle's travel apart on joint 1 (4 mrad; the axis can
    do 6 in a 4 ms cycle)."""
    cell = load_cell()
    a, b, c = cell.neutral.copy(), cell.neutral.copy(), cell.neutral.copy()
    b[1] += 0.004
    c[1] -= 0.004
    return a, b, c


def _joints(reply):
    return parse_sensor(reply).joints


def test_a_controller_numbering_from_one_again_after_its_timeout_is_a_new_session(
        bridge, monkeypatch):
    """After messages 1..60 at A the controller falls silent beyond its timeout and starts
    again from 1 at B: the first STALE_RUN old-numbered messages go unanswered (a duplicate
    or an overtaken message), the next is answered from B as a new session, and the stream
    goes on from there."""
    monkeypatch.setattr(robot.link.egm_session, "PEER_SILENCE", 0.3)
    a, b, _ = _feedbacks()
    with controller() as sock:
        for n in range(1, 61):
            assert _joints(exchange(sock, bridge, robot_message(n, a))) == pytest.approx(a[1:])
        time.sleep(0.4)
        answers = [exchange(sock, bridge, robot_message(n, b), timeout=0.05)
                   for n in range(1, STALE_RUN + 11)]
    assert all(r is None for r in answers[:STALE_RUN])
    assert all(r is not None for r in answers[STALE_RUN:])
    assert _joints(answers[STALE_RUN]) == pytest.approx(b[1:], abs=1e-9)
    assert _joints(answers[-1]) == pytest.approx(b[1:], abs=1e-9)
    time.sleep(0.05)
    assert bridge.counts["dropped_stale"] == STALE_RUN
    assert bridge.counts["replies"] == 60 + 10
    assert sum("controller restarted" in e for e in bridge.player.events) == 1


def test_a_jump_in_the_numbering_while_streaming_goes_on_from_the_reference(bridge):
    """Forward by SESSION_GAP - 1: the same session; by SESSION_GAP, and back by it, while
    the controller streams: numbered again, and the replies go on from the bridge's own
    reference (no jump to the reported position); back by SESSION_GAP - 1: stale,
    unanswered."""
    a, b, c = _feedbacks()
    with controller() as sock:
        for n in range(1, 11):
            assert exchange(sock, bridge, robot_message(n, a)) is not None
        same = exchange(sock, bridge, robot_message(10 + SESSION_GAP - 1, b))
        top = 10 + SESSION_GAP - 1 + SESSION_GAP
        jumped = exchange(sock, bridge, robot_message(top, b))
        stale = exchange(sock, bridge, robot_message(top - SESSION_GAP + 1, c), timeout=0.05)
        back = exchange(sock, bridge, robot_message(top - SESSION_GAP, c))
    for reply in (same, jumped, back):
        assert _joints(reply) == pytest.approx(a[1:], abs=1e-9)
    assert stale is None
    assert sum("numbering again" in e for e in bridge.player.events) == 2
    assert not any("controller restarted" in e for e in bridge.player.events)


@pytest.mark.parametrize("offset", [0.5, 0.1])
def test_a_spoofed_restart_from_the_controllers_own_port_is_not_believed(bridge, offset):
    """While the controller streams, datagrams from its own address and port with fresh
    numbers (far ahead within a session, and beyond it) report joint 1 ``offset`` rad away
    (0.5, and 0.1: more than the axis can travel in the 20 ms each waits for a reply): not
    answered, counted, no new session; the controller's next messages are answered as
    before, from the same reference."""
    a, _, _ = _feedbacks()
    spoofed = a.copy()
    spoofed[1] += offset
    with controller() as sock:
        before = [exchange(sock, bridge, robot_message(n, a)) for n in range(1, 21)]
        fake = exchange(sock, bridge, robot_message(SESSION_GAP, spoofed), timeout=0.02)
        fresh = exchange(sock, bridge, robot_message(30 + SESSION_GAP, spoofed), timeout=0.02)
        after = [exchange(sock, bridge, robot_message(n, a)) for n in range(21, 31)]
    time.sleep(0.05)
    assert all(r is not None for r in before + after)
    assert fake is None and fresh is None
    assert _joints(after[-1]) == pytest.approx(a[1:], abs=1e-9)
    assert bridge.counts["dropped_implausible"] == 2
    assert not any("controller restarted" in e for e in bridge.player.events)


def test_only_the_configured_controller_port_is_served(tmp_path):
    """With ``controller_port`` set, EGM from any other port of the controller's address is
    foreign, before and after the controller is heard and after any silence."""
    import socket

    from robot.link.ports import free_port

    port = free_port(socket.SOCK_DGRAM)
    bridge = make_bridge(tmp_path, controller_port=port)
    bridge.start()
    a, _, _ = _feedbacks()
    try:
        with controller() as other, controller(port=port) as sock:
            assert exchange(other, bridge, robot_message(1, a), timeout=0.1) is None
            replies = [exchange(sock, bridge, robot_message(n, a)) for n in range(1, 6)]
            time.sleep(robot.link.egm_session.PEER_SILENCE + 0.1)
            late = exchange(other, bridge, robot_message(7, a), timeout=0.1)
            again = exchange(sock, bridge, robot_message(8, a))
        time.sleep(0.05)
        assert all(r is not None for r in replies) and late is None and again is not None
        assert bridge.counts["dropped_foreign"] == 2 and bridge.counts["replies"] == 6
    finally:
        bridge.close()


def _broken(seq, feedback):
    """An EgmRobot that decodes and is numbered but whose feedback is not finite."""
    bad = feedback.copy()
    bad[2] = np.nan
    return robot_message(seq, bad)


def test_a_message_whose_values_are_unusable_is_dropped_and_counted(bridge):
    """Non-finite feedback cannot be verified: such a message is never answered, taken or
    published, and counts as malformed once; the stream goes on with the next good one."""
    a, _, _ = _feedbacks()
    with controller() as sock:
        first = [exchange(sock, bridge, _broken(n, a), timeout=0.1) for n in (1, 2)]
        time.sleep(0.02)
        assert bridge.counts["dropped_malformed"] == 2 and first == [None, None]
        assert exchange(sock, bridge, robot_message(3, a)) is not None
        later = [exchange(sock, bridge, _broken(n, a), timeout=0.05) for n in (4, 5)]
        assert exchange(sock, bridge, robot_message(6, a)) is not None
    time.sleep(0.05)
    assert later == [None, None]
    assert bridge.counts["dropped_malformed"] == 4
    assert bridge.counts["replies"] == 2 and bridge.counts["controller_messages"] == 6


def _without_planned_track(data: bytes) -> bytes:
    from robot.proto import egm_pb2

    message = egm_pb2.EgmRobot()
    message.ParseFromString(data)
    del message.planned.externalJoints.joints[:]
    return message.SerializeToString()


def _without_clock(data: bytes) -> bytes:
    from robot.proto import egm_pb2

    message = egm_pb2.EgmRobot()
    message.ParseFromString(data)
    message.feedBack.ClearField("time")
    return message.SerializeToString()


def test_the_joint_state_follows_the_feedback_with_the_controllers_clock(bridge):
    """The feedback changes in mid-session: joints/state carries each message's feedback
    and plan; a zero clock says zero, and so does a message without one; a planned track of
    exactly 0 m says 0, and a message without a planned track says the measured one."""
    a, b, _ = _feedbacks()
    a[0], b[0] = 0.37, 0.374
    planned_zero = b.copy()
    planned_zero[0] = 0.0
    messages = [robot_message(1, a, time_s=0.0), robot_message(2, a, time_s=0.0),
                robot_message(3, b, time_s=0.0, planned=planned_zero),
                _without_planned_track(robot_message(4, b, time_s=0.0)),
                _without_clock(robot_message(5, b, time_s=3.0))]
    with Listener(bridge, bridge.keys.joint_state) as listener:
        time.sleep(0.2)
        with controller() as sock:
            for n, data in enumerate(messages, start=1):
                assert exchange(sock, bridge, data) is not None
                # one at a time: the state is published best effort (dropped under
                # congestion), and this test is about its content, not its delivery
                assert len(listener.wait_for(n, timeout=10.0)) >= n, n
        states = [decode(JointState, s) for s in listener.wait_for(5, timeout=10.0)]
    assert len(states) == 5
    assert list(states[1].positions) == pytest.approx(a.tolist(), abs=1e-9)
    assert list(states[3].positions) == pytest.approx(b.tolist(), abs=1e-9)
    assert all(s.controller_time == 0.0 for s in states)
    assert list(states[2].planned) == pytest.approx(planned_zero.tolist(), abs=1e-9)
    assert list(states[3].planned) == pytest.approx(b.tolist(), abs=1e-9)


def test_the_controllers_datagram_is_served_before_a_flood_queued_ahead_of_it(bridge):
    """200 foreign datagrams (half EgmRobot, half garbage, from another port of the
    controller's address) wait in the kernel ahead of the controller's next message: the
    controller is served first (the bridge has read at most one batch of the flood when it
    handles it), and every foreign datagram is dropped and counted, none answered."""
    import os
    import threading

    a, _, _ = _feedbacks()
    real, gate, seen = bridge._drain, threading.Event(), []
    gate.set()

    def gated(sock, channel, *limit):
        gate.wait()
        return real(sock, channel, *limit)

    real_handle = bridge._handle

    def handle(sock, channel, data, address, received_ns):
        if address == controller_address[0]:
            seen.append(bridge.counts["dropped_foreign"])
        return real_handle(sock, channel, data, address, received_ns)

    bridge._drain, bridge._handle = gated, handle
    controller_address = [None]
    with controller() as sock, controller() as flood:
        controller_address[0] = sock.getsockname()
        for n in range(1, 6):
            assert exchange(sock, bridge, robot_message(n, a)) is not None
        gate.clear()
        time.sleep(0.05)  # the EGM thread holds before its next read
        target = (bridge.config.egm.bridge_address, bridge.config.egm.bridge_port)
        for k in range(200):
            flood.sendto(robot_message(k + 1, a) if k % 2 else os.urandom(60), target)
        sock.sendto(robot_message(6, a), target)
        gate.set()
        assert sock.recv(65535) is not None
        deadline = time.monotonic() + 5
        while bridge.counts["dropped_foreign"] < 200 and time.monotonic() < deadline:
            time.sleep(0.01)
        flood.settimeout(0.05)
        with pytest.raises(OSError):
            flood.recv(65535)
    assert seen[-1] <= 16
    assert bridge.counts["dropped_foreign"] == 200 and bridge.counts["replies"] == 6


def test_a_controller_back_with_its_robot_moved_is_believed_after_steady_feedback(
        bridge, monkeypatch):
    """The controller falls silent beyond its timeout, and comes back from its port with the
    robot 0.1 rad away on joint 1 (moved by its own program between the sessions): not
    believed, said once, until it has streamed RESYNC_CYCLES steady messages; then a new
    session from where it says the robot is."""
    from robot.link.egm_admission import RESYNC_CYCLES

    monkeypatch.setattr(robot.link.egm_session, "PEER_SILENCE", 0.3)
    a, _, _ = _feedbacks()
    moved = a.copy()
    moved[1] += 0.1
    with controller() as sock:
        for n in range(1, 11):
            assert exchange(sock, bridge, robot_message(n, a)) is not None
        time.sleep(0.4)
        back = [exchange(sock, bridge, robot_message(n, moved), timeout=0.02)
                for n in range(11, 11 + RESYNC_CYCLES + 5)]
    assert back[:RESYNC_CYCLES - 1] == [None] * (RESYNC_CYCLES - 1)
    assert all(r is not None for r in back[RESYNC_CYCLES - 1:])
    assert _joints(back[-1]) == pytest.approx(moved[1:], abs=1e-9)
    events = list(bridge.player.events)
    assert sum("not believed" in e for e in events) == 1
    assert any("robot moved" in e for e in events)
