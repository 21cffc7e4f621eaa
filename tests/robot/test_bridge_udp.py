"""The bridge over real UDP and Zenoh on loopback, in this process: bad datagrams and
foreign senders are dropped and counted, and a joint command beyond a limit never reaches
the controller."""

import os
import socket
import time

import numpy as np
import pytest

from robot.bridge import EgmBridge
from robot.cell import load_cell
from robot.egm import parse_sensor, robot_bytes
from robot.hil import free_port, link_toml
from robot.link_config import load_link
from robot.link_messages import Stamper, encode_joint_command
from robot.trajectory import JointCommand
from robot.zenoh_session import open_session


@pytest.fixture()
def bridge(tmp_path):
    path = tmp_path / "link.toml"
    path.write_text(link_toml(f"t{os.getpid()}", free_port(), free_port(socket.SOCK_DGRAM),
                              free_port(socket.SOCK_DGRAM), "same", 0.004, 0.1))
    config = load_link(path)
    bridge = EgmBridge(config, load_cell())
    bridge.start()
    yield bridge
    bridge.close()


def _controller(address="127.0.0.1"):
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind((address, 0))
    sock.settimeout(0.3)
    return sock


def _exchange(sock, bridge, data):
    sock.sendto(data, (bridge.config.egm.bridge_address, bridge.config.egm.bridge_port))
    try:
        return sock.recv(65535)
    except TimeoutError:
        return None


def test_bad_datagrams_are_dropped_and_counted(bridge):
    cell = load_cell()
    rng = np.random.default_rng(3)
    good = robot_bytes(1, 0, cell.neutral, cell.neutral, True, "running", "running", 0.0)
    with _controller() as sock:
        for _ in range(20):
            assert _exchange(sock, bridge, rng.bytes(int(rng.integers(1, 200)))) is None
        assert _exchange(sock, bridge, good[:-3]) is None  # truncated inside its last field
        reply = _exchange(sock, bridge, good)
    assert reply is not None
    time.sleep(0.05)  # the bridge counts a reply just after sending it
    assert parse_sensor(reply).joints == pytest.approx(cell.neutral[1:])  # holds where it is
    assert bridge.counts["dropped_malformed"] >= 20 and bridge.counts["replies"] == 1


def test_egm_from_a_foreign_address_is_ignored(bridge):
    cell = load_cell()
    good = robot_bytes(1, 0, cell.neutral, cell.neutral, True, "running", "running", 0.0)
    with _controller("127.0.0.2") as sock:
        assert _exchange(sock, bridge, good) is None
    assert bridge.counts["dropped_foreign"] == 1 and bridge.counts["replies"] == 0


def test_a_command_beyond_a_limit_never_reaches_the_controller(bridge):
    cell = load_cell()
    session = open_session(bridge.config)
    publisher = session.declare_publisher(bridge.keys.joint_command)
    stamper = Stamper()
    position = cell.neutral.copy()
    replies = []
    try:
        with _controller() as sock:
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
                    publisher.put(encode_joint_command(command, stamper, "test"))
                data = robot_bytes(n + 1, n * 4, cell.neutral, cell.neutral, True, "running",
                                   "running", n * 0.004)
                reply = _exchange(sock, bridge, data)
                if reply is not None:
                    replies.append(parse_sensor(reply))
                time.sleep(0.004)
    finally:
        publisher.undeclare()
        session.close()
    joints = np.array([r.joints for r in replies])
    assert len(replies) == 400
    assert np.all(joints <= cell.upper[1:] + 1e-9) and np.all(joints >= cell.lower[1:] - 1e-9)
    assert bridge.player.counts["commands"] > 50  # the stream, bad part included, arrived
