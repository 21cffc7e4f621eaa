"""Hostile input at the link's processes: random, truncated, foreign and absurd joint commands
and EGM datagrams while the bridge serves the mock controller (separate processes, real UDP
and Zenoh on loopback). Whatever arrives: no thread of the bridge dies, the controller never
faults, every input is accounted for (taken, refused or dropped as late), and no position the
controller is given or reaches lies outside the working limits or inside the collision
margin.

Bounded by default (a few seconds each); ROBOCUE_ADVERSARIAL_SECONDS runs them longer.
"""

from __future__ import annotations

import os
import socket
import time

import numpy as np
import pytest

from robot.cell import load_cell
from robot.clearance_anchor import ClearanceAnchor, chain_levers
from robot.collision import CollisionFilter
from robot.egm import robot_bytes
from robot.hil import HilCell
from robot.link_messages import JointState, Stamper, decode, encode_joint_command
from robot.model import RobotModel
from robot.proto import link_pb2
from robot.trajectory import JointCommand

pytestmark = [pytest.mark.adversarial, pytest.mark.hil]

SECONDS = float(os.environ.get("ROBOCUE_ADVERSARIAL_SECONDS", "6"))
CYCLE = 0.004


class Delivered:
    """The controller's feedback and planned positions, as the bridge publishes them."""

    def __init__(self):
        self.positions: list[np.ndarray] = []

    def __call__(self, sample) -> None:
        state = decode(JointState, sample.payload.to_bytes())
        self.positions.append(np.array(state.positions))
        if len(state.planned) == 7:
            self.positions.append(np.array(state.planned))


def _assert_inside_limits_and_margin(positions: list[np.ndarray]) -> None:
    cell = load_cell()
    model = RobotModel(cell)
    collision = CollisionFilter(model)
    anchor = ClearanceAnchor(collision, chain_levers(model))
    q = np.array(positions)
    assert len(q) > 100
    assert np.all(q >= cell.lower - 1e-6) and np.all(q <= cell.upper + 1e-6)
    for point in q:
        if not anchor.cover(point[None, :]):
            distance = collision.clearance(point).distance
            assert distance >= cell.collision.margin - collision.DISTANCE_TOLERANCE, point


def _legit(cell, n: int) -> JointCommand:
    """Command n of a smooth in-limit stream: q1 and q4 swaying ±0.15 rad at 0.4 Hz."""
    t = (n + np.arange(4)) * CYCLE
    w = 2 * np.pi * 0.4
    positions = np.repeat(cell.neutral[None, :], 4, axis=0)
    velocities = np.zeros_like(positions)
    for joint in (1, 4):
        positions[:, joint] += 0.15 * np.sin(w * t)
        velocities[:, joint] = 0.15 * w * np.cos(w * t)
    return JointCommand(n * CYCLE, CYCLE, positions, velocities, np.zeros_like(positions))


def _walk(cell, k: int, n: int) -> JointCommand:
    """Command n of a stream walking joint 2 forward at 0.5 rad/s from neutral, k cycles in:
    inside its limits, into the track after about a second."""
    positions = np.repeat(cell.neutral[None, :], 4, axis=0)
    velocities = np.zeros_like(positions)
    positions[:, 2] += 0.5 * (k + np.arange(4)) * CYCLE
    velocities[:, 2] = 0.5
    return JointCommand(n * CYCLE, CYCLE, positions, velocities, np.zeros_like(positions))


def _hostile(cell, rng, n: int, stamper: Stamper, replay: list[bytes]) -> tuple[bytes, str]:
    """One hostile joint command and what must become of it: 'refused' or 'late' (dropped as
    late). Random and truncated bytes are drawn from a fixed seed: none decodes."""
    kind = int(rng.integers(0, 9))
    command = _legit(cell, n)
    positions = command.positions.copy()
    if kind == 0:
        return rng.bytes(int(rng.integers(1, 400))), "refused"
    if kind == 1:
        data = encode_joint_command(command, stamper, "legit")
        return data[:int(rng.integers(1, len(data) - 1))], "refused"
    if kind == 2:
        positions[int(rng.integers(0, 4)), int(rng.integers(0, 7))] = rng.choice(
            [np.nan, np.inf, -np.inf])
    elif kind == 3:
        positions[:, int(rng.integers(0, 7))] = rng.choice([1e8, 1000.0, -1e300, 1e9, 7.0])
    elif kind == 4:
        velocities = command.velocities.copy()
        velocities[:, int(rng.integers(0, 7))] = 50.0  # far above any axis's speed
        absurd = JointCommand(command.t, CYCLE, positions, velocities, command.accelerations)
        return encode_joint_command(absurd, Stamper(), "absurd"), "refused"
    elif kind == 5:
        message = link_pb2.JointCommand(schema=int(rng.choice([0, 2, 99])), seq=n, axes=7,
                                        t=command.t, cycle=CYCLE)
        message.positions.extend(positions.ravel().tolist())
        message.velocities.extend(command.velocities.ravel().tolist())
        return message.SerializeToString(), "refused"
    elif kind == 6:
        message = link_pb2.JointCommand(schema=1, seq=n, axes=int(rng.choice([0, 6, 8])),
                                        t=command.t, cycle=float(rng.choice([CYCLE, 0.0, -1.0])))
        message.positions.extend(positions.ravel()[:int(rng.integers(0, 28))].tolist())
        return message.SerializeToString(), "refused"
    elif kind == 7 and replay:
        return replay[int(rng.integers(0, len(replay)))], "late"
    else:
        return rng.bytes(int(rng.integers(1, 40))), "refused"
    absurd = JointCommand(command.t, CYCLE, positions, command.velocities, command.accelerations)
    return encode_joint_command(absurd, Stamper(), "absurd"), "refused"


def _foreign_egm(cell, rng) -> bytes:
    if rng.random() < 0.5:
        return rng.bytes(int(rng.integers(1, 300)))
    off = cell.neutral + rng.normal(0.0, 1.0, 7)
    return robot_bytes(int(rng.integers(1, 100_000)), 0, off, off, True, "running", "running", 0.0)


def test_hostile_joint_commands_and_egm_datagrams_never_reach_the_robot(tmp_path):
    cell = load_cell()
    rng = np.random.default_rng(20261215)
    delivered = Delivered()
    sent = {"legit": 0, "taken": 0, "refused": 0, "late": 0, "foreign": 0}
    intrusion = range(int(0.3 * SECONDS / CYCLE), int(0.65 * SECONDS / CYCLE))
    with HilCell(tmp_path) as hil, socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as intruder:
        intruder.bind(("127.0.0.1", 0))
        bridge = (hil.config.egm.bridge_address, hil.config.egm.bridge_port)
        hil.watch(hil.keys.joint_state, delivered)
        publisher = hil.session.declare_publisher(hil.keys.joint_command)
        stamper, intruder_stamper, replay = Stamper(), Stamper(), []
        try:
            start = time.monotonic()
            for n in range(int(SECONDS / CYCLE)):
                if n % 4 == 0 and n not in intrusion:
                    data = encode_joint_command(_legit(cell, n), stamper, "legit")
                    publisher.put(data)
                    replay.append(data)
                    sent["legit"] += 1
                if n % 4 == 0 and n in intrusion:
                    # Another publisher takes over, smooth and inside the limits, walking the
                    # cabin into the track: taken, and stopped by the clearance guard.
                    publisher.put(encode_joint_command(_walk(cell, n - intrusion.start, n),
                                                       intruder_stamper, "intruder"))
                    sent["taken"] += 1
                if rng.random() < 0.3:
                    data, kind = _hostile(cell, rng, n, stamper, replay[:-4])
                    publisher.put(data)
                    sent[kind] += 1
                if rng.random() < 0.2:
                    intruder.sendto(_foreign_egm(cell, rng), bridge)
                    sent["foreign"] += 1
                # Paced on absolute deadlines: the streams keep the controller's clock.
                time.sleep(max(0.0, start + (n + 1) * CYCLE - time.monotonic()))
            total = sum(v for k, v in sent.items() if k != "foreign")

            def accounted(h):
                s = h.bridge_status
                return s.commands + s.commands_refused + s.commands_late == total

            hil.wait_for(accounted, 10.0, "every joint command accounted for")
            replies = hil.bridge_status.replies
            hil.wait_for(lambda h: h.bridge_status.replies > replies + 50, 10.0,
                         "the bridge still answering")
        finally:
            publisher.undeclare()
        bridge_status, controller_status = hil.bridge_status, hil.controller_status
        assert hil.bridge.popen.poll() is None and hil.controller.popen.poll() is None
    assert controller_status.faults == 0, controller_status.fault
    assert controller_status.motors_on and controller_status.mci_state == "running"
    assert bridge_status.internal_errors == 0, bridge_status.fault
    assert bridge_status.commands_refused == sent["refused"]
    assert bridge_status.commands_late == sent["late"]
    assert bridge_status.commands == sent["legit"] + sent["taken"]
    assert bridge_status.dropped_foreign == sent["foreign"]
    _assert_inside_limits_and_margin(delivered.positions)
