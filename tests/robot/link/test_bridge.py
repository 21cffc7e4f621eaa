"""The bridge over real UDP and Zenoh on loopback, in this process: bad datagrams and
foreign senders are dropped and counted, and a joint command beyond a limit never reaches
the controller."""

import collections
import math
import time

import numpy as np
import pytest

from robot.cell import load_cell
from robot.joint_command import JointCommand
from robot.link.egm import parse_sensor, robot_bytes
from robot.link.messages import JointState, decode
from robot.model.collision import CollisionFilter
from robot.model.kinematics import RobotModel
from tests.robot.link.bridge_support import (
    Listener,
    Publisher,
    at_rest,
    controller,
    exchange,
    robot_message,
)


def test_bad_datagrams_are_dropped_and_counted(bridge):
    cell = load_cell()
    rng = np.random.default_rng(3)
    good = robot_bytes(1, 0, cell.neutral, cell.neutral, True, "running", "running", 0.0)
    with controller() as sock:
        # The bad ones first, then a good one: in order on loopback, so the one reply that
        # comes back must be the good one's (none of the bad ones was answered).
        address = (bridge.config.egm.bridge_address, bridge.config.egm.bridge_port)
        for _ in range(20):
            sock.sendto(rng.bytes(int(rng.integers(1, 200))), address)
        sock.sendto(good[:-3], address)  # truncated inside its last field
        reply = exchange(sock, bridge, good)
        sock.settimeout(0.1)
        with pytest.raises(TimeoutError):
            sock.recv(65535)
    assert reply is not None
    time.sleep(0.05)  # the bridge counts a reply just after sending it
    assert parse_sensor(reply).joints == pytest.approx(cell.neutral[1:])  # holds where it is
    assert bridge.counts["dropped_malformed"] == 21 and bridge.counts["replies"] == 1
    assert bridge.counts["controller_messages"] == 1


def test_egm_from_a_foreign_address_is_ignored(bridge):
    cell = load_cell()
    good = robot_bytes(1, 0, cell.neutral, cell.neutral, True, "running", "running", 0.0)
    with controller("127.0.0.2") as sock:
        assert exchange(sock, bridge, good, timeout=0.3) is None
    assert bridge.counts["dropped_foreign"] == 1 and bridge.counts["replies"] == 0


def test_a_command_beyond_a_limit_never_reaches_the_controller(bridge):
    cell = load_cell()
    position = cell.neutral.copy()
    replies = []
    with Publisher(bridge, source="test") as publisher, controller() as sock:
        for n in range(400):
            if n % 4 == 0:
                # A stream that walks joint 3 up at 0.3 rad/s and then far past its limit.
                k = np.arange(4)[:, None]
                setpoints = np.repeat(position[None, :], 4, axis=0)
                setpoints[:, 3] = position[3] + (k[:, 0] + 1) * 0.004 * 0.3
                position = setpoints[-1].copy()
                if n > 200:
                    setpoints[:, 3] = cell.upper[3] + 0.5
                velocity = np.zeros_like(setpoints)
                velocity[:, 3] = 0.3
                command = JointCommand(n * 0.004, 0.004, setpoints, velocity, np.zeros_like(setpoints))
                publisher.put(command)
            data = robot_bytes(n + 1, n * 4, cell.neutral, cell.neutral, True, "running",
                               "running", n * 0.004)
            reply = exchange(sock, bridge, data)
            if reply is not None:
                replies.append(parse_sensor(reply))
            time.sleep(0.004)
    joints = np.array([r.joints for r in replies])
    assert len(replies) == 400
    assert np.all(joints <= cell.upper[1:] + 1e-9) and np.all(joints >= cell.lower[1:] - 1e-9)
    assert bridge.player.counts["commands"] > 50  # the stream, bad part included, arrived


def _walk(cell, joint, speed, until):
    """A 60 Hz-like stream (4 setpoints every 4th cycle) that moves ``joint`` from neutral at
    ``speed`` [rad/s] up to ``until`` [rad] and holds there: command n covers cycles n..n+3."""
    def command(n):
        if n % 4:
            return None
        k = np.arange(n, n + 4)
        setpoints = np.repeat(cell.neutral[None, :], 4, axis=0)
        setpoints[:, joint] = np.minimum(cell.neutral[joint] + (k + 1) * 0.004 * speed, until)
        velocity = np.zeros_like(setpoints)
        velocity[:, joint] = np.where(setpoints[:, joint] < until, speed, 0.0)
        return JointCommand(n * 0.004, 0.004, setpoints, velocity, np.zeros_like(setpoints))
    return command


def _drive(bridge, cycles, stream, before_cycle=None, feedback=None):
    """Plays the controller against the in-process bridge for ``cycles`` cycles with the
    joint commands of ``stream(n)`` published on Zenoh; returns the parsed replies (None for
    a cycle without one). ``before_cycle(n, sock)`` runs first in every cycle."""
    cell = load_cell()
    replies = []
    position = cell.neutral.copy() if feedback is None else feedback
    with Publisher(bridge, source="test") as publisher, controller() as sock:
        for n in range(cycles):
            if before_cycle is not None:
                before_cycle(n, sock)
            command = stream(n)
            if command is not None:
                publisher.put(command)
            data = robot_bytes(n + 1, n * 4, position, position, True, "running",
                               "running", n * 0.004)
            reply = exchange(sock, bridge, data)
            replies.append(None if reply is None else parse_sensor(reply))
            if reply is not None:
                position = np.concatenate(([position[0]], replies[-1].joints))
            time.sleep(0.004)
    return replies


def test_commands_outside_the_working_limits_are_refused_before_the_player(bridge):
    """q1 = 1000 rad and 1e8 rad, finite: refused and counted, the robot does not move, the
    bridge keeps answering."""
    cell = load_cell()

    def absurd(n):
        if n % 4 or n >= 200:
            return None
        setpoints = np.repeat(cell.neutral[None, :], 4, axis=0)
        setpoints[:, 1] = 1000.0 if n % 8 else 1e8
        return JointCommand(n * 0.004, 0.004, setpoints, np.zeros_like(setpoints),
                            np.zeros_like(setpoints))

    replies = _drive(bridge, 250, absurd)
    assert all(r is not None for r in replies)
    joints = np.array([r.joints for r in replies])
    assert np.abs(joints - cell.neutral[1:]).max() < 1e-9
    assert bridge.counts["commands_refused"] == 50 and bridge.player.counts["commands"] == 0
    assert bridge.status().fault == "" and bridge.counts["internal_errors"] == 0


@pytest.mark.parametrize("where", ["player.next", "_publish_state", "_publish_status"])
def test_an_exception_on_the_egm_thread_is_a_safe_stop_and_a_visible_fault(bridge, where):
    """Something on the EGM thread raises once while the robot moves (the player, or the
    publications before and after the next reference is made): the bridge goes on
    answering, brakes the robot to rest from the last reference sent, within the
    acceleration limit, and says why in its status (fresh commands are then joined again,
    as after any stop)."""
    cell = load_cell()
    owner = bridge.player if where == "player.next" else bridge
    name = where.split(".")[-1]
    real, failed_at = getattr(owner, name), []

    def failing(*args, **kwargs):
        # Once, the first time it runs with joint 3 well under way (300 cycles in).
        if not failed_at and bridge.counts["replies"] >= 300:
            failed_at.append(bridge.counts["replies"])
            raise RuntimeError("deliberate failure")
        return real(*args, **kwargs)

    setattr(owner, name, failing)
    # Every event kept (the status shows the last 20): on a busy host the stream's stops and
    # resumptions after the failure can be more than that.
    bridge.player.events = collections.deque(bridge.player.events)
    replies = _drive(bridge, 500, _walk(cell, 3, 0.3, cell.upper[3] - 0.05))
    assert sum(r is None for r in replies) <= 1  # at most the cycle that failed
    joint = np.array([math.nan if r is None else r.joints[2] for r in replies])
    speeds = np.diff(joint) / 0.004
    k = failed_at[0]
    assert np.nanmin(speeds[k - 20:k - 2]) > 0.2  # it was moving
    assert np.nanmin(abs(speeds[k:k + 150])) < 1e-6  # and came to rest
    assert np.nanmax(np.abs(np.diff(speeds))) / 0.004 <= cell.axes[3].acceleration * 1.05
    status = bridge.status()
    assert status.internal_errors == 1 and "deliberate failure" in status.fault
    events = list(status.events)
    failed = next(k for k, e in enumerate(events) if "deliberate failure" in e)
    assert "at rest: holding" in events[failed + 1:]


def test_egm_from_another_port_of_the_controller_address_is_foreign(bridge):
    """Twenty valid EgmRobot from a second port (mixed numbering, feedback 1 rad off) while
    the controller is served: dropped and counted, never answered, no restart."""
    cell = load_cell()
    off = cell.neutral.copy()
    off[1] += 1.0
    rng = np.random.default_rng(11)
    intruder = controller()
    heard = []

    def intrude(n, sock):
        if 20 <= n < 60 and n % 2 == 0:
            data = robot_bytes(int(rng.integers(1, 10_000)), n * 4, off, off, True, "running",
                               "running", n * 0.004)
            intruder.sendto(data, (bridge.config.egm.bridge_address, bridge.config.egm.bridge_port))
            try:
                heard.append(intruder.recv(65535))
            except TimeoutError:
                pass

    with intruder:
        intruder.settimeout(0.001)
        replies = _drive(bridge, 100, lambda n: None, before_cycle=intrude)
    assert heard == [] and bridge.counts["dropped_foreign"] == 20
    joints = np.array([r.joints for r in replies])
    assert np.abs(joints - cell.neutral[1:]).max() < 1e-9
    assert not any("restart" in e or "new session" in e for e in bridge.status().events)


def test_an_in_limit_stream_into_the_track_is_stopped_short_of_the_margin(bridge):
    """Joint 2 walked forward at 0.3 rad/s inside its limits until the cabin would meet the
    track: the clearance guard stops it, and no reply ever comes inside the margin."""
    cell = load_cell()
    replies = _drive(bridge, 500, _walk(cell, 2, 0.3, cell.neutral[2] + 0.6))
    collision = CollisionFilter(RobotModel(cell))
    joints = np.array([r.joints for r in replies])
    assert joints[:, 1].max() > cell.neutral[2] + 0.2  # it did move toward the track
    closest = min(collision.clearance(np.concatenate(([cell.neutral[0]], q))).distance
                  for q in joints)
    assert closest >= cell.collision.margin - 1e-3  # FCL's distance tolerance
    assert bridge.status().clearance_stops >= 1


def test_a_fault_that_does_not_pass_ends_the_egm_thread(bridge):
    """Every round of the EGM thread fails: it waits a cycle between tries, then ends (so
    ``robocue bridge`` exits on it) and says why."""
    def broken(*args):
        raise OSError("deliberate failure")

    bridge._drain = broken
    cell = load_cell()
    good = robot_bytes(1, 0, cell.neutral, cell.neutral, True, "running", "running", 0.0)
    with controller() as sock:
        deadline = time.monotonic() + 20.0
        while bridge.serving and time.monotonic() < deadline:
            sock.sendto(good, (bridge.config.egm.bridge_address, bridge.config.egm.bridge_port))
            time.sleep(0.004)
    assert not bridge.serving
    assert bridge.counts["internal_errors"] >= 250
    assert "ended after" in bridge.status().fault and "deliberate failure" in bridge.status().fault


def test_a_controller_back_on_a_new_port_after_a_silence_is_a_new_session(bridge, monkeypatch):
    """The bound port falls silent for longer than PEER_SILENCE; the controller comes back
    from another port where it left the robot: served from where it reports the robot, as a
    new session. Before the silence is over the new port is foreign."""
    import robot.link.egm_session

    monkeypatch.setattr(robot.link.egm_session, "PEER_SILENCE", 0.3)
    cell = load_cell()
    settled = cell.neutral.copy()
    settled[1] += 0.01  # within what the last session can have left it
    with controller() as first, controller() as second:
        for n in range(20):
            data = robot_bytes(n + 1, n * 4, cell.neutral, cell.neutral, True, "running",
                               "running", n * 0.004)
            assert exchange(first, bridge, data) is not None
        early = robot_bytes(1, 0, settled, settled, True, "running", "running", 0.0)
        assert exchange(second, bridge, early, timeout=0.3) is None  # still foreign
        time.sleep(0.4)
        replies = [exchange(second, bridge, robot_bytes(n + 1, n * 4, settled, settled, True,
                                                         "running", "running", n * 0.004))
                   for n in range(1, 20)]
    assert all(r is not None for r in replies)
    assert parse_sensor(replies[-1]).joints == pytest.approx(settled[1:])
    assert any("new session" in e for e in bridge.status().events)


def test_a_silent_channel_is_not_taken_over_by_a_sender_elsewhere(bridge, monkeypatch):
    """While the controller is silent beyond PEER_SILENCE, another port of its address
    reporting the robot somewhere it cannot be (0.5 rad off on joint 1) is not believed: no
    reply, no joint state with its position, counted; the controller itself, back where it
    left the robot, is served again."""
    import robot.link.egm_session

    monkeypatch.setattr(robot.link.egm_session, "PEER_SILENCE", 0.3)
    cell = load_cell()
    fake = cell.neutral.copy()
    fake[1] += 0.5
    states = Listener(bridge, bridge.keys.joint_state)
    try:
        with controller() as real, controller() as intruder:
            for n in range(20):
                assert exchange(real, bridge, robot_message(n + 1, cell.neutral)) is not None
            time.sleep(0.4)
            taken = [exchange(intruder, bridge, robot_message(n, fake), timeout=0.05)
                     for n in range(1, 30)]
            back = [exchange(real, bridge, robot_message(n, cell.neutral))
                    for n in range(21, 30)]
        time.sleep(0.2)
        positions = [list(decode(JointState, payload).positions) for payload in states.samples]
    finally:
        states.close()
    assert taken == [None] * len(taken)
    assert all(r is not None for r in back)
    assert bridge.counts["dropped_implausible"] == len(taken)
    assert positions and all(abs(p[2] - cell.neutral[2]) < 1e-9 for p in positions)


def test_a_repeated_or_overtaken_egm_message_is_not_answered(bridge):
    """A controller that sends every datagram twice (same sequence number) gets one reply per
    number; an older one arriving after newer ones gets none; both are counted as stale."""
    cell = load_cell()

    def message(n):
        return robot_bytes(n, n * 4, cell.neutral, cell.neutral, True, "running", "running",
                           n * 0.004)

    unanswered = 0
    with controller() as sock:
        for n in range(1, 11):
            assert exchange(sock, bridge, message(n)) is not None
            sock.settimeout(0.05)
            unanswered += exchange(sock, bridge, message(n)) is None
            sock.settimeout(2.0)
        sock.settimeout(0.05)
        late = exchange(sock, bridge, message(5))
        sock.settimeout(2.0)
        assert exchange(sock, bridge, message(11)) is not None  # the stream goes on
    time.sleep(0.05)  # the bridge counts a reply just after sending it
    assert unanswered == 10 and late is None
    assert bridge.counts["dropped_stale"] == 11 and bridge.counts["replies"] == 11


def test_replies_are_numbered_one_by_one_on_the_bridges_clock_with_the_track(bridge):
    """Each reply carries the next sequence number (one more per message sent), the bridge's
    own clock in milliseconds since it started, and, before any command, the reported
    position at rest, the track in the same message (track = "same")."""
    cell = load_cell()
    feedback = cell.neutral.copy()
    feedback[0] = 0.37
    started = time.monotonic()
    numbers, clocks, sent = [], [], []
    with controller() as sock:
        for n in range(1, 31):
            sent.append(time.monotonic())
            reply = exchange(sock, bridge, robot_bytes(n, n * 4, feedback, feedback, True,
                                                        "running", "running", n * 0.004))
            assert reply is not None
            time.sleep(0.005)
            message = parse_sensor(reply)
            numbers.append(message.seq)
            clocks.append(message.tm_ms)
            assert message.track == pytest.approx(0.37, abs=1e-9)
            assert message.joints == pytest.approx(feedback[1:], abs=1e-9)
            assert not message.joint_speeds.any() and message.track_speed == 0.0
    elapsed_ms = (time.monotonic() - started) * 1000
    assert numbers == list(range(numbers[0], numbers[0] + 30)) and numbers[0] == 1
    assert clocks == sorted(clocks) and 0 <= clocks[0] <= clocks[-1]
    # A reply is made ready a cycle ahead: its clock may lag its exchange by one interval.
    assert (sent[-2] - sent[0]) * 1000 - 3 <= clocks[-1] - clocks[0] <= elapsed_ms + 2
    assert clocks[-1] < 60_000  # milliseconds since the bridge started, not since boot
    assert bridge.counts["controller_messages"] == 30
    # The reply latency, from the kernel's receipt of each datagram to the reply: every one
    # counted, each positive and a fraction of a second at most (microseconds, normally).
    p50, p99, worst = bridge.latency.summary()
    assert bridge.latency.total == 30 and 0 < p50 <= p99 and 0 < worst < 0.5


def _publish_at_rest(bridge, count, beyond=None, pause=0.05):
    """Publishes ``count`` commands at rest at neutral as publisher "pub", numbered from 1,
    ``pause`` [s] apart; command ``beyond`` puts joint 1 at 1000 rad."""
    cell = load_cell()
    with Publisher(bridge) as publisher:
        for n in range(1, count + 1):
            position = cell.neutral.copy()
            if n == beyond:
                position[1] = 1000.0
            publisher.put(at_rest(position, n * 0.016))
            time.sleep(pause)


def test_a_refused_command_takes_its_number_from_its_publisher(bridge):
    """Command #2 of a publisher is refused (beyond a limit): #3 does not count as following
    a lost command, and the refusal is recorded with the number and the publisher."""
    _publish_at_rest(bridge, 3, beyond=2)
    deadline = time.monotonic() + 2.0
    while bridge.player.counts["commands"] < 2 and time.monotonic() < deadline:
        time.sleep(0.01)
    assert bridge.counts["commands_refused"] == 1 and bridge.player.counts["commands"] == 2
    assert bridge.player.counts["commands_lost"] == 0
    refusals = [e for e in bridge.player.events if e.startswith("refused a joint command: ")]
    assert len(refusals) == 1 and "#2 from pub" in refusals[0]


def test_an_exception_taking_a_joint_command_is_a_visible_fault_and_a_stop(bridge):
    """The Zenoh side raises while taking a command: counted, named in the status as the
    command it was serving, every player stopping; the next command is taken again."""
    real, calls = bridge.player.add, []

    def failing(*args, **kwargs):
        calls.append(1)
        if len(calls) == 1:
            raise RuntimeError("deliberate failure")
        return real(*args, **kwargs)

    bridge.player.add = failing
    _publish_at_rest(bridge, 2, pause=0.1)
    status = bridge.status()
    assert status.internal_errors == 1
    assert status.fault == "internal error serving a joint command: RuntimeError: deliberate failure"
    assert bridge.player.counts["failure_stops"] == 1 and len(calls) == 2
    assert bridge.player.counts["commands"] == 1


def test_the_joint_state_carries_the_controllers_time_feedback_and_plan(bridge):
    """What the controller reports is published on joints/state as it came: its clock, the
    feedback of the seven axes and the planned position (the track's own when reported)."""
    from robot.link.messages import JointState, decode

    cell = load_cell()
    feedback, planned = cell.neutral.copy(), cell.neutral.copy()
    feedback[0], planned[0] = 0.31, 0.33
    planned[1:] += 0.01
    with Listener(bridge, bridge.keys.joint_state) as listener:
        time.sleep(0.2)
        with controller() as sock:
            for n in range(1, 6):
                assert exchange(sock, bridge, robot_bytes(n, n * 4, feedback, planned, True,
                                                          "running", "running", 12.5 + n)) is not None
        states = listener.wait_for(5, timeout=10.0)  # returns once all five are in
    # The state is published dropping rather than blocking the EGM cycle, so a busy host may
    # lose some; each that arrives carries what its controller message said.
    decoded = sorted((decode(JointState, s) for s in states), key=lambda s: s.controller_time)
    assert decoded and {s.controller_time for s in decoded} <= {12.5 + n for n in range(1, 6)}
    state = decoded[-1]
    assert list(state.positions) == pytest.approx(feedback.tolist(), abs=1e-9)
    assert list(state.planned) == pytest.approx(planned.tolist(), abs=1e-9)
    assert state.motors_on and state.mci_state == "running" and state.rapid_state == "running"
