"""The bridge's two set-ups beyond the default, over real UDP and Zenoh on loopback: the
track on an EGM channel of its own, and lockstep (simulated time: a reply waits until the
commands cover its cycle)."""

import threading
import time

import numpy as np
import pytest

import robot.link.bridge
from robot.cell import load_cell
from robot.joint_command import JointCommand
from robot.link.egm import ROBOT, TRACK, parse_sensor
from tests.robot.link.bridge_support import (
    Listener,
    Publisher,
    at_rest,
    controller,
    exchange,
    make_bridge,
    robot_message,
)


def _track_walk(cell, speed):
    """Commands (4 setpoints every 4th cycle) that move the track from neutral at ``speed``
    [m/s] and leave the joints at neutral: command n covers cycles n..n+3."""
    def command(n):
        k = np.arange(n, n + 4)
        setpoints = np.repeat(cell.neutral[None, :], 4, axis=0)
        setpoints[:, 0] = cell.neutral[0] + (k + 1) * 0.004 * speed
        velocity = np.zeros_like(setpoints)
        velocity[:, 0] = speed
        return JointCommand(n * 0.004, 0.004, setpoints, velocity, np.zeros_like(setpoints))
    return command


def test_the_track_on_its_own_channel_is_served_on_its_own_port(tmp_path):
    """track = "own": the robot's messages (joints only) and the track's (track only) come
    on two ports; each channel's replies carry only its axes, are numbered from 1 on their
    own, and the track's follow a stream that moves the track; the joint state is published
    once per robot message, with the track the track's channel reported."""
    bridge = make_bridge(tmp_path, track="own")
    bridge.start()
    cell = load_cell()
    walk = _track_walk(cell, 0.2)
    robot_replies, track_replies, sent_track = [], [], set()
    try:
        with (Listener(bridge, bridge.keys.joint_state) as states, Publisher(bridge) as publisher,
              controller() as robot_sock, controller() as track_sock):
            time.sleep(0.2)
            feedback = cell.neutral.copy()
            for n in range(300):
                if n % 4 == 0:
                    publisher.put(walk(n))
                data = robot_message(n + 1, feedback, channel=ROBOT, track_mode="own")
                robot_replies.append(parse_sensor(exchange(robot_sock, bridge, data)))
                data = robot_message(n + 1, feedback, channel=TRACK, track_mode="own")
                track_replies.append(parse_sensor(exchange(track_sock, bridge, data,
                                                           port=bridge.config.egm.track_port)))
                sent_track.add(float(feedback[0]))
                feedback[0] = track_replies[-1].track
                time.sleep(0.004)
            published = states.wait_for(299, timeout=10.0)
    finally:
        bridge.close()
    assert all(r.track is None and r.joints is not None for r in robot_replies)
    assert all(r.joints is None and r.track is not None for r in track_replies)
    assert [r.seq for r in robot_replies] == list(range(1, 301))
    assert [r.seq for r in track_replies] == list(range(1, 301))
    track = np.array([r.track for r in track_replies])
    assert track[-1] - cell.neutral[0] > 0.1  # it followed the stream
    speed = np.diff(track[-50:]) / 0.004
    assert np.all((speed > 0.1) & (speed < 0.3))  # joining the stream's 0.2 m/s
    joints = np.array([r.joints for r in robot_replies])
    assert np.abs(joints - cell.neutral[1:]).max() < 1e-6
    # Published dropping rather than blocking the EGM cycle (a busy host loses some): at most
    # one state per robot message after the track's channel has first spoken (the first
    # robot message comes before it: no state, rather than one claiming a track at 0), each
    # with a track position that channel reported.
    from robot.link.messages import JointState, decode

    assert 0 < len(published) <= 299
    tracks = [decode(JointState, p).positions[0] for p in published]
    assert all(t in sent_track for t in tracks)
    assert set(bridge.players) == {ROBOT, TRACK}


@pytest.fixture()
def lockstep(tmp_path, monkeypatch):
    monkeypatch.setattr(robot.link.bridge, "LOCKSTEP_WAIT", 0.25)
    bridge = make_bridge(tmp_path, lockstep=True)
    bridge.start()
    yield bridge
    bridge.close()


def test_a_lockstep_reply_waits_for_the_commands_that_cover_its_cycle(lockstep):
    """No command yet: the reply comes after LOCKSTEP_WAIT, holding where the controller is.
    A command published 80 ms after the next message: the reply comes once it is there,
    not before and not at the wait's end."""
    bridge, cell = lockstep, load_cell()
    with Publisher(bridge) as publisher, controller(timeout=1.0) as sock:
        time.sleep(0.2)
        started = time.monotonic()
        first = exchange(sock, bridge, robot_message(1, cell.neutral))
        waited = time.monotonic() - started
        later = threading.Timer(0.08, lambda: publisher.put(at_rest(cell.neutral, 0.004, 8)))
        started = time.monotonic()
        later.start()
        second = exchange(sock, bridge, robot_message(2, cell.neutral))
        answered = time.monotonic() - started
        later.join()
    assert 0.24 <= waited < 0.5
    assert parse_sensor(first).joints == pytest.approx(cell.neutral[1:], abs=1e-9)
    assert second is not None and 0.075 <= answered < 0.2


def test_lockstep_plays_every_setpoint_in_its_own_cycle(lockstep):
    """A stream that holds joint 3 for 100 cycles and then speeds it up at 1 rad/s², each
    command published just before the first of the four cycles it covers: once joined, each
    reply is within a cycle of its own cycle's setpoint, not some lead behind (as the
    real-time player would play it, 50 ms here)."""
    bridge, cell = lockstep, load_cell()
    accel = 1.0

    def setpoint(k):
        t = np.maximum(k + 1 - 100, 0) * 0.004
        return cell.neutral[3] + 0.5 * accel * t**2, accel * t

    replies = []
    with Publisher(bridge) as publisher, controller() as sock:
        time.sleep(0.2)
        position = cell.neutral.copy()
        for n in range(200):
            if n % 4 == 0:
                setpoints = np.repeat(cell.neutral[None, :], 4, axis=0)
                velocity = np.zeros_like(setpoints)
                setpoints[:, 3], velocity[:, 3] = setpoint(np.arange(n, n + 4))
                publisher.put(JointCommand(n * 0.004, 0.004, setpoints, velocity,
                                           np.zeros_like(setpoints)))
            reply = parse_sensor(exchange(sock, bridge, robot_message(n + 1, position)))
            replies.append(reply)
            position = np.concatenate(([position[0]], reply.joints))
    joint = np.array([r.joints[2] for r in replies])
    target, speed = setpoint(np.arange(200))
    assert joint[-1] - cell.neutral[3] > 0.05  # it moved with the stream
    assert np.all(np.abs(target - joint)[120:] <= 1.05 * speed[120:] * 0.004 + 1e-6)
    assert bridge.player.state == "following"
