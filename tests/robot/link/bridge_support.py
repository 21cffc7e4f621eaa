"""What the bridge's tests share: a bridge on loopback with free ports, a controller socket,
one EGM exchange, and joint commands published over Zenoh as a pipeline would."""

from __future__ import annotations

import os
import socket
import threading
import time

import numpy as np

from robot.cell import load_cell
from robot.joint_command import JointCommand
from robot.link.bridge import EgmBridge
from robot.link.config import load_link
from robot.link.egm import ROBOT, robot_bytes
from robot.link.launcher import link_toml
from robot.link.messages import Stamper, encode_joint_command
from robot.link.ports import free_port
from robot.link.zenoh_session import open_session


def loopback_link(tmp_path, name: str, track: str = "same", lockstep: bool = False,
                  controller_port: int = 0):
    """``tmp_path``/link.toml: the shipped link on loopback, on ports nobody else holds, the
    cell named ``name`` and this process (so that key spaces of tests do not meet), a 4 ms
    cycle and a 0.1 s watchdog; returns its path."""
    path = tmp_path / "link.toml"
    text = link_toml(f"{name}{os.getpid()}", free_port(), free_port(socket.SOCK_DGRAM),
                     free_port(socket.SOCK_DGRAM), track, 0.004, 0.1, lockstep=lockstep)
    if controller_port:
        text = text.replace("controller_port = 0", f"controller_port = {controller_port}")
    path.write_text(text)
    return path


def make_bridge(tmp_path, track: str = "same", lockstep: bool = False,
                controller_port: int = 0) -> EgmBridge:
    """A bridge (not started) for the shipped cell on loopback ports nobody else holds."""
    path = loopback_link(tmp_path, "t", track, lockstep, controller_port)
    return EgmBridge(load_link(path), load_cell())


def controller(address: str = "127.0.0.1", port: int = 0, timeout: float = 2.0) -> socket.socket:
    """A UDP socket playing the robot controller; a reply is waited for ``timeout`` [s] (a
    busy host answers late, and a test expecting none says how long it waits)."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind((address, port))
    sock.settimeout(timeout)
    return sock


def exchange(sock: socket.socket, bridge: EgmBridge, data: bytes, port: int | None = None,
             timeout: float | None = None) -> bytes | None:
    """Sends one datagram to the bridge (its robot port unless ``port``) and returns the
    reply, or None when none comes within the socket's timeout (or ``timeout`` [s])."""
    egm = bridge.config.egm
    sock.sendto(data, (egm.bridge_address, port or egm.bridge_port))
    previous = sock.gettimeout()
    if timeout is not None:
        sock.settimeout(timeout)
    try:
        return sock.recv(65535)
    except TimeoutError:
        return None
    finally:
        sock.settimeout(previous)


def robot_message(seq: int, feedback: np.ndarray, time_s: float | None = None,
                  channel: str = ROBOT, track_mode: str = "same",
                  planned: np.ndarray | None = None) -> bytes:
    """An EgmRobot numbered ``seq`` reporting ``feedback`` (seven SI axes)."""
    return robot_bytes(seq, seq * 4, feedback, feedback if planned is None else planned, True,
                       "running", "running", seq * 0.004 if time_s is None else time_s,
                       channel, track_mode)


def at_rest(position: np.ndarray, t: float, points: int = 4) -> JointCommand:
    """A joint command holding ``position`` from ``t`` [s] on the 4 ms grid."""
    setpoints = np.repeat(np.asarray(position, float)[None, :], points, axis=0)
    return JointCommand(t, 0.004, setpoints, np.zeros_like(setpoints), np.zeros_like(setpoints))


class Publisher:
    """Joint commands onto the bridge's key, numbered by the publisher ``source``."""

    def __init__(self, bridge: EgmBridge, source: str = "pub"):
        self.session = open_session(bridge.config)
        self.publisher = self.session.declare_publisher(bridge.keys.joint_command)
        self.stamper = Stamper()
        self.source = source

    def put(self, command: JointCommand, seq: int | None = None) -> None:
        if seq is not None:
            self.stamper.seq = seq - 1
        self.publisher.put(encode_joint_command(command, self.stamper, self.source))

    def put_bytes(self, data: bytes) -> None:
        self.publisher.put(data)

    def close(self) -> None:
        self.publisher.undeclare()
        self.session.close()

    def __enter__(self) -> Publisher:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class Listener:
    """Everything published on one key, as bytes, from a session of its own; made once the
    started bridge's publisher of that key knows of it (a busy host connects the sessions
    late, and what is published before that reaches nobody)."""

    def __init__(self, bridge: EgmBridge, key: str, timeout: float = 10.0):
        self.samples: list[bytes] = []
        self.times: list[float] = []
        self._lock = threading.Lock()
        self.session = open_session(bridge.config)
        self.subscriber = self.session.declare_subscriber(key, self._take)
        publisher = next((p for p in getattr(bridge, "_publishers", {}).values()
                          if str(p.key_expr) == key), None)
        deadline = time.monotonic() + timeout
        while (publisher is not None and not publisher.matching_status.matching
               and time.monotonic() < deadline):
            time.sleep(0.01)

    def _take(self, sample) -> None:
        with self._lock:
            self.samples.append(sample.payload.to_bytes())
            self.times.append(time.monotonic())

    def wait_for(self, count: int, timeout: float = 2.0) -> list[bytes]:
        deadline = time.monotonic() + timeout
        while len(self.samples) < count and time.monotonic() < deadline:
            time.sleep(0.01)
        with self._lock:
            return list(self.samples)

    def close(self) -> None:
        self.subscriber.undeclare()
        self.session.close()

    def __enter__(self) -> Listener:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def wait_until(condition, timeout: float = 2.0) -> bool:
    deadline = time.monotonic() + timeout
    while not condition() and time.monotonic() < deadline:
        time.sleep(0.01)
    return condition()
