"""The one joint-command publisher: each command on the wire once, numbered in order under
the publisher's own source name, decodable as the bridge decodes it."""

import os
import time

import numpy as np

from robot.joint_command import JointCommand
from robot.link.command_publisher import JointCommandPublisher
from robot.link.config import load_link
from robot.link.messages import decode_joint_command
from robot.link.zenoh_session import Keys, close_session, open_session
from tests.robot.link.bridge_support import loopback_link


def test_commands_arrive_in_order_numbered_under_one_source(tmp_path):
    path = loopback_link(tmp_path, "cp")
    config = load_link(path)
    keys = Keys.of(config)
    received = []
    listener = open_session(config, listen=True)
    subscriber = listener.declare_subscriber(
        keys.joint_command, lambda s: received.append(decode_joint_command(s.payload.to_bytes())))
    session = open_session(config)
    first = JointCommandPublisher(session, keys, "test", lossless=True)
    second = JointCommandPublisher(session, keys, "test")
    try:
        deadline = time.monotonic() + 10.0
        while not received and time.monotonic() < deadline:  # until the route is up
            first.put(JointCommand(0.0, 0.004, np.zeros((1, 7)), np.zeros((1, 7)),
                                   np.zeros((1, 7))))
            time.sleep(0.05)
        received.clear()
        for k in range(5):
            q = np.full((4, 7), 0.01 * k)
            first.put(JointCommand(k / 60, 0.004, q, q * 0, q * 0))
        second.put(JointCommand(1.0, 0.004, np.ones((4, 7)), np.zeros((4, 7)), np.zeros((4, 7))))
        deadline = time.monotonic() + 10.0
        while len(received) < 6 and time.monotonic() < deadline:
            time.sleep(0.02)
    finally:
        first.undeclare()
        first.undeclare()  # a second time does nothing
        second.undeclare()
        close_session(session, ())
        close_session(listener, (subscriber,))
    ours = [r for r in received if r.source == first.source]
    assert [r.command.t for r in ours] == [k / 60 for k in range(5)]
    assert [r.seq for r in ours] == list(range(ours[0].seq, ours[0].seq + 5))
    assert np.array_equal(ours[-1].command.positions, np.full((4, 7), 0.04))
    other = [r for r in received if r.source == second.source]
    assert second.source != first.source and [r.seq for r in other] == [1]
    assert first.source.startswith("test-") and str(os.getpid()) in first.source
