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
import threading
import time

import numpy as np
import pytest

from aircraft.sample import AircraftSample, FlightPhase
from pipeline.chain.motion_chain import MotionChain
from pipeline.chain.motion_service import serve_motion
from pipeline.cueing.config import load_config
from pipeline.cueing.washouts.registry import make_stage
from robot.cell import load_cell
from robot.joint_command import JointCommand
from robot.link.config import load_link
from robot.link.egm import robot_bytes, sensor_bytes
from robot.link.launcher import LinkProcesses, link_toml
from robot.link.messages import JointState, Stamper, decode, encode_aircraft_state, encode_joint_command
from robot.link.mock.controller import MockController
from robot.link.ports import free_port
from robot.model.clearance_anchor import ClearanceAnchor, chain_levers
from robot.model.collision import CollisionFilter
from robot.model.kinematics import RobotModel
from robot.motion.stage import RobotMotionStage
from robot.proto import link_pb2

pytestmark = [pytest.mark.adversarial, pytest.mark.hil]

SECONDS = float(os.environ.get("ROBOCUE_ADVERSARIAL_SECONDS", "6"))
CYCLE = 0.004


class Delivered:
    """The controller's feedback and planned positions, as the bridge publishes them."""

    def __init__(self):
        self.positions: list[np.ndarray] = []
        self.feedback: list[tuple[float, np.ndarray]] = []
        """(arrival [s, monotonic], feedback positions)."""

    def __call__(self, sample) -> None:
        state = decode(JointState, sample.payload.to_bytes())
        self.positions.append(np.array(state.positions))
        self.feedback.append((time.monotonic(), self.positions[-1]))
        if len(state.planned) == 7:
            self.positions.append(np.array(state.planned))

    def motion_since(self, start: float) -> float:
        """The largest range [m, rad] of any axis's feedback since ``start`` [s, monotonic]."""
        recent = np.array([q for t, q in self.feedback if t >= start])
        return float(np.ptp(recent, axis=0).max()) if len(recent) else 0.0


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
        data = encode_joint_command(command, Stamper(), "legit")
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
        return encode_joint_command(absurd, stamper, "legit"), "refused"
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
    # In the legitimate publisher's numbering: refused, and not counted as a loss after.
    absurd = JointCommand(command.t, CYCLE, positions, command.velocities, command.accelerations)
    return encode_joint_command(absurd, stamper, "legit"), "refused"


def _foreign_egm(cell, rng) -> bytes:
    if rng.random() < 0.5:
        return rng.bytes(int(rng.integers(1, 300)))
    off = cell.neutral + rng.normal(0.0, 1.0, 7)
    return robot_bytes(int(rng.integers(1, 100_000)), 0, off, off, True, "running", "running", 0.0)


def test_hostile_joint_commands_and_egm_datagrams_never_reach_the_robot(tmp_path):
    cell = load_cell()
    rng = np.random.default_rng(20261215)
    delivered = Delivered()
    sent = {"legit": 0, "second source": 0, "refused": 0, "late": 0, "foreign": 0}
    intrusion = range(int(0.3 * SECONDS / CYCLE), int(0.65 * SECONDS / CYCLE))
    with LinkProcesses(tmp_path) as hil, socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as intruder:
        intruder.bind(("127.0.0.1", 0))
        bridge = (hil.config.egm.bridge_address, hil.config.egm.bridge_port)
        hil.watch(hil.keys.joint_state, delivered)
        publisher = hil.open_session("motion").declare_publisher(hil.keys.joint_command)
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
                    # Another publisher with the chain's credentials, smooth and inside the
                    # limits, walking the cabin into the track: refused as a second source,
                    # then, the chain silent, taken and stopped by the clearance guard.
                    publisher.put(encode_joint_command(_walk(cell, n - intrusion.start, n),
                                                       intruder_stamper, "intruder"))
                    sent["second source"] += 1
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
                return (s.commands + s.commands_refused + s.commands_late
                        + s.commands_foreign == total)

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
    # One source at a time: the second is refused while the chain's streams; once the chain's
    # has been silent beyond the watchdog (it publishes only hostile commands, refused, during
    # the intrusion) the second takes over, and the chain's, back, is the one refused. Each
    # refused command is refused once, in one count.
    assert bridge_status.commands_foreign > 0
    assert bridge_status.commands_refused <= sent["refused"]
    assert bridge_status.commands_late <= sent["late"]
    assert bridge_status.commands <= sent["legit"] + sent["second source"]
    assert bridge_status.commands_lost == 0
    assert bridge_status.dropped_foreign == sent["foreign"]
    _assert_inside_limits_and_margin(delivered.positions)


def _aircraft(t: float) -> AircraftSample:
    """A gentle roll and pitch oscillation in level flight at time t [s]."""
    w = 2 * np.pi * 0.3
    phi, p = 0.2 * np.sin(w * t), 0.2 * w * np.cos(w * t)
    theta, q = 0.05 * np.sin(0.5 * w * t), 0.025 * w * np.cos(0.5 * w * t)
    return AircraftSample(t=t, fx=0.5 * np.sin(w * t), fy=0.0, fz=-9.81, p=p, q=q, r=0.0,
                          pdot=-0.2 * w * w * np.sin(w * t), qdot=0.0, rdot=0.0, phi=phi,
                          theta=theta, psi=1.4, lat=0.77, lon=0.45, alt_msl=400.0,
                          alt_agl=300.0, climb_rate=0.0, airspeed=50.0, groundspeed=50.0,
                          mach=0.15, nz=1.0, wow=False, phase=FlightPhase.CRUISE)


def _hostile_state(rng, t: float, replay: list[bytes]) -> tuple[bytes, str]:
    """One hostile aircraft state and what must become of it: 'refused', 'stale', 'jump' or
    'taken' (finite or not, absurd values are the cueing stage's input guard's to hold)."""
    kind = int(rng.integers(0, 8))
    message = link_pb2.AircraftState()
    message.ParseFromString(encode_aircraft_state(_aircraft(t), Stamper()))
    if kind == 0:
        return rng.bytes(int(rng.integers(1, 300))), "refused"
    if kind == 1:
        message.t = float(rng.choice([np.nan, np.inf, -np.inf]))
        return message.SerializeToString(), "refused"
    if kind == 2:
        del message.specific_force[int(rng.integers(0, 3))]
        return message.SerializeToString(), "refused"
    if kind == 3:
        message.phase, message.schema = "hovering", int(rng.choice([1, 7]))
        return message.SerializeToString(), "refused"
    if kind == 4 and replay:
        return replay[int(rng.integers(0, len(replay)))], "stale"
    if kind == 5:
        message.t = t + float(rng.choice([5.0, 1e9, 1e300]))
        return message.SerializeToString(), "jump"
    # Absurd but decodable, a little later than the last legit state: the input guard holds.
    message.t = t + 1e-4
    vectors = ((message.specific_force, message.angular_velocity) if kind == 6
               else (message.angular_acceleration, message.attitude))
    vector = vectors[int(rng.integers(0, 2))]
    vector[int(rng.integers(0, 3))] = float(rng.choice([np.nan, np.inf, 1e30, -1e12]))
    return message.SerializeToString(), "taken"


def test_hostile_aircraft_states_through_the_motion_chain_leave_the_robot_safe(tmp_path):
    """Random, truncated, replayed, far-future and absurd aircraft states into the cueing and
    robot-motion stages (``robocue motion`` in a thread), whose commands go to the bridge
    and the mock controller: every state accounted for, no fault, nothing delivered outside
    the limits or inside the margin."""
    cell = load_cell()
    rng = np.random.default_rng(1215)
    delivered = Delivered()
    sent = {"taken": 0, "refused": 0, "stale": 0, "jump": 0}
    chain = MotionChain(make_stage("optimal", load_config()), RobotMotionStage(RobotModel(cell)))
    with LinkProcesses(tmp_path) as hil:
        hil.watch(hil.keys.joint_state, delivered)
        stop, ready, result = threading.Event(), threading.Event(), {}
        motion = threading.Thread(target=lambda: result.update(
            serve_motion(load_link(hil.link_file("motion")), chain, stop, ready=ready.set)))
        motion.start()
        publisher = None
        try:
            assert ready.wait(20.0)
            publisher = hil.open_session("flight").declare_publisher(hil.keys.aircraft_state)
            stamper, replay = Stamper(), []
            # Until the subscription is known and a first command is back (1e-4 s apart,
            # before the first state of the flight proper).
            deadline = time.monotonic() + 20.0
            while (hil.bridge_status is None or hil.bridge_status.commands == 0) and (
                    time.monotonic() < deadline):
                publisher.put(encode_aircraft_state(_aircraft(sent["taken"] * 1e-4), stamper))
                sent["taken"] += 1
                time.sleep(0.05)
            assert sent["taken"] < 160
            lost_in_warm_up = sent["taken"]
            start, frames = time.monotonic(), int(SECONDS * 60)
            for k in range(1, frames + 1):
                t = k / 60
                data = encode_aircraft_state(_aircraft(t), stamper)
                publisher.put(data)
                replay.append(data)
                sent["taken"] += 1
                if k == frames - 30:
                    tail = time.monotonic()
                # The last 1.5 s are clean: the input guard lets the flight through again.
                if k < frames - 90 and rng.random() < 0.3:
                    data, kind = _hostile_state(rng, t, replay[:-2])
                    publisher.put(data)
                    sent[kind] += 1
                time.sleep(max(0.0, start + k / 60 - time.monotonic()))
            expected = sent["taken"] - lost_in_warm_up
            hil.wait_for(lambda h: h.bridge_status.commands >= expected, 20.0,
                         "the chain's commands at the bridge")
        finally:
            stop.set()
            motion.join(timeout=20.0)
            if publisher is not None:
                publisher.undeclare()
        hil.wait_for(lambda h: h.bridge_status.commands == result["frames"], 10.0,
                     "every joint command at the bridge")
        bridge_status, controller_status = hil.bridge_status, hil.controller_status
    # Warm-up states sent before the subscription was known never arrived: at most those.
    assert sent["taken"] - lost_in_warm_up <= result["frames"] <= sent["taken"]
    assert result["refused"] == sent["refused"] and result["jump"] == sent["jump"]
    assert result["stale"] == sent["stale"] and result["retimed"] == 0
    assert result["dropped"] == 0
    assert controller_status.faults == 0, controller_status.fault
    assert bridge_status.internal_errors == 0 and bridge_status.commands_refused == 0
    assert delivered.motion_since(tail) > 1e-3  # the robot follows the flight again
    _assert_inside_limits_and_margin(delivered.positions)


def test_hostile_datagrams_at_the_mock_controller_are_dropped_and_counted(tmp_path):
    """The mock IRC5 served by a well-behaved sensor while a stranger on another port sends it
    well-formed references far off, random and truncated datagrams, and the sensor itself
    now and then garbage: the stranger's are counted foreign, the garbage malformed, and
    the robot neither moves nor faults."""
    cell = load_cell()
    rng = np.random.default_rng(4032)
    sensor = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    stranger = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    mock = None
    sent = {"foreign": 0, "malformed": 0}
    try:
        sensor.bind(("127.0.0.1", 0))
        sensor.settimeout(2.0)
        stranger.bind(("127.0.0.1", 0))
        path = tmp_path / "link.toml"
        path.write_text(link_toml(f"adv{os.getpid()}", free_port(), sensor.getsockname()[1],
                                  free_port(socket.SOCK_DGRAM), "same", CYCLE, 0.1, priority=0))
        mock = MockController(load_link(path), cell, with_zenoh=False)
        mock.start()
        seq, end = 0, time.monotonic() + SECONDS / 2
        while time.monotonic() < end:
            _, controller = sensor.recvfrom(65535)
            seq += 1
            sensor.sendto(sensor_bytes(seq, seq * 4, cell.neutral, np.zeros(7)), controller)
            if rng.random() < 0.5:
                off = cell.neutral + rng.normal(0.0, 0.5, 7)
                data = sensor_bytes(int(rng.integers(seq, seq + 5)), 0, off, np.zeros(7))
                choice = rng.random()
                if choice < 0.3:
                    data = rng.bytes(int(rng.integers(1, 200)))
                elif choice < 0.6:
                    data = data[:int(rng.integers(1, len(data)))]
                stranger.sendto(data, controller)
                sent["foreign"] += 1
            if rng.random() < 0.05:
                sensor.sendto(b"\xff" + rng.bytes(int(rng.integers(0, 100))), controller)
                sent["malformed"] += 1
        time.sleep(0.05)
        status = mock.status()
        position = mock.servo.position.copy()
    finally:
        if mock is not None:
            mock.close()
        sensor.close()
        stranger.close()
    assert status.faults == 0 and status.motors_on and status.mci_state == "running"
    assert status.dropped_foreign == sent["foreign"]
    assert status.malformed_replies == sent["malformed"]
    assert np.abs(position - cell.neutral).max() < 1e-9
