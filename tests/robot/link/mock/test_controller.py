"""The mock controller: what it drops it counts, and its status reports the counts."""

import os
import socket
import time

import numpy as np

from robot.cell import load_cell
from robot.link.config import load_link
from robot.link.egm import sensor_bytes
from robot.link.launcher import link_toml
from robot.link.mock.controller import MockController
from robot.link.ports import free_port


def test_foreign_and_malformed_datagrams_are_counted_and_reported(tmp_path):
    """A well-formed EgmSensor from another port is foreign; garbage from the bridge's port
    is malformed; neither reaches the servo, both show in the status."""
    bridge = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    stranger = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    mock = None
    try:
        bridge.bind(("127.0.0.1", 0))
        bridge.settimeout(5.0)
        path = tmp_path / "link.toml"
        path.write_text(link_toml(f"mock{os.getpid()}", free_port(), bridge.getsockname()[1],
                                  free_port(socket.SOCK_DGRAM), "same", 0.004, 0.1, priority=0))
        mock = MockController(load_link(path), load_cell(), with_zenoh=False)
        mock.start()
        _, controller = bridge.recvfrom(65535)  # its first EgmRobot: where it listens
        stranger.sendto(sensor_bytes(1, 0, np.full(7, 0.1), np.zeros(7)), controller)
        bridge.sendto(b"\xff\xff\xff", controller)
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline:
            status = mock.status()
            if status.dropped_foreign and status.malformed_replies:
                break
            time.sleep(0.01)
        assert status.dropped_foreign == 1 and status.malformed_replies == 1
        assert status.replies == 0 and status.faults == 0
    finally:
        if mock is not None:
            mock.close()
        bridge.close()
        stranger.close()
