"""ABB EGM on the wire: ``EgmRobot`` from the controller, ``EgmSensor`` from the bridge.

The messages are those of ``robot/proto/egm.proto`` (written from the RobotWare 7 field
table, docs/reference/egm.md). This module converts between them and robocue's SI axis vectors
(track [m] then joints 1..6 [rad]): joints travel in degrees, the track, a linear external
axis, in millimetres; speed references in deg/s and mm/s.

The track is sent in one of two ways, as the controller is set up: in the robot channel's
external axes ("same"), or on a channel of its own whose messages carry only external axes
("own"). ``channel`` says which of the two channels a message belongs to.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from google.protobuf.message import DecodeError

from robot.errors import MessageError
from robot.proto import egm_pb2

DEG = 180.0 / math.pi
MM = 1000.0

ROBOT, TRACK = "robot", "track"
"""The two channels: the robot's (joints, and the track when it rides along) and the
track's own."""

_MCI = {egm_pb2.EgmMCIState.MCI_UNDEFINED: "undefined", egm_pb2.EgmMCIState.MCI_ERROR: "error",
        egm_pb2.EgmMCIState.MCI_STOPPED: "stopped", egm_pb2.EgmMCIState.MCI_RUNNING: "running"}
_RAPID = {egm_pb2.EgmRapidCtrlExecState.RAPID_UNDEFINED: "undefined",
          egm_pb2.EgmRapidCtrlExecState.RAPID_STOPPED: "stopped",
          egm_pb2.EgmRapidCtrlExecState.RAPID_RUNNING: "running"}
_MCI_CODE = {name: code for code, name in _MCI.items()}
_RAPID_CODE = {name: code for code, name in _RAPID.items()}


@dataclass(frozen=True, slots=True)
class ControllerMessage:
    """One ``EgmRobot``, in SI. joints (6, rad) and track [m] are the measured feedback, None
    when the message does not carry them (the track's own channel has no joints; the robot
    channel has no track unless it rides along); planned likewise. time [s] is the
    controller's feedback clock."""

    seq: int
    tm_ms: int
    joints: np.ndarray | None
    track: float | None
    planned_joints: np.ndarray | None
    planned_track: float | None
    motors_on: bool
    mci_state: str
    rapid_state: str
    utilization: float | None
    time: float | None


@dataclass(frozen=True, slots=True)
class SensorMessage:
    """One ``EgmSensor``, in SI: position references and speed references (joints [rad,
    rad/s], track [m, m/s]; None when the message does not carry them)."""

    seq: int
    tm_ms: int
    joints: np.ndarray | None
    track: float | None
    joint_speeds: np.ndarray | None
    track_speed: float | None


def _finite(values, what: str) -> np.ndarray:
    # Checked as plain floats: numpy's per-call cost dominates for six values, every cycle.
    listed = [float(v) for v in values]
    if not all(map(math.isfinite, listed)):
        raise MessageError(f"{what}: non-finite value")
    return np.array(listed)


def decode_robot(data: bytes) -> egm_pb2.EgmRobot:
    """The protobuf ``EgmRobot`` of a datagram, checked only for what identifies one (it
    decodes, and its header says MSGTYPE_DATA): enough to answer it."""
    return _parsed(egm_pb2.EgmRobot, data, "MSGTYPE_DATA")


def _parsed(kind, data: bytes, mtype: str):
    """A message of protobuf class ``kind`` from ``data`` whose header has type ``mtype`` (a
    name of ``EgmHeader.MessageType``); raises :class:`MessageError`."""
    message = kind()
    try:
        message.ParseFromString(data)
    except (DecodeError, RuntimeError, ValueError) as exc:
        raise MessageError(f"{kind.__name__}: cannot decode: {exc}") from None
    if not message.HasField("header") or message.header.mtype != egm_pb2.EgmHeader.MessageType.Value(mtype):
        raise MessageError(f"{kind.__name__}: no header of type {mtype}")
    return message


def parse_robot(data: bytes) -> ControllerMessage:
    """An ``EgmRobot`` datagram; anything else (not protobuf, another message type, missing
    header, joints that are not six, non-finite values) raises :class:`MessageError`."""
    return robot_values(decode_robot(data))


def robot_values(message: egm_pb2.EgmRobot) -> ControllerMessage:
    """The SI values of a decoded ``EgmRobot`` (raises :class:`MessageError` on joints that
    are not six or non-finite values)."""
    header = message.header

    def axes(container, field: str):
        joints = track = None
        if container.HasField("joints") and container.joints.joints:
            if len(container.joints.joints) != 6:
                raise MessageError(f"EgmRobot: {field} has {len(container.joints.joints)} joints")
            joints = _finite(container.joints.joints, field) / DEG
        if container.HasField("externalJoints") and container.externalJoints.joints:
            track = float(_finite(container.externalJoints.joints[:1], field)[0]) / MM
        return joints, track

    joints, track = axes(message.feedBack, "feedBack")
    planned_joints, planned_track = axes(message.planned, "planned")
    clock = None
    if message.feedBack.HasField("time"):
        clock = message.feedBack.time.sec + message.feedBack.time.usec * 1e-6
    return ControllerMessage(
        header.seqno, header.tm, joints, track, planned_joints, planned_track,
        message.motorState.state == egm_pb2.EgmMotorState.MOTORS_ON,
        _MCI.get(message.mciState.state, "undefined"),
        _RAPID.get(message.rapidExecState.state, "undefined"),
        message.utilizationRate if message.HasField("utilizationRate") else None, clock)


def sensor_bytes(seq: int, tm_ms: int, positions: np.ndarray, velocities: np.ndarray,
                 channel: str = ROBOT, track_mode: str = "same") -> bytes:
    """The ``EgmSensor`` for one controller cycle: positions and velocities are the seven SI
    axes (track first); the channel and the track set-up pick what the message carries."""
    message = egm_pb2.EgmSensor()
    header = message.header
    header.seqno = seq & 0xFFFFFFFF
    header.tm = tm_ms & 0xFFFFFFFF
    header.mtype = egm_pb2.EgmHeader.MSGTYPE_CORRECTION
    p, v = np.asarray(positions, float), np.asarray(velocities, float)
    if channel == ROBOT:
        message.planned.joints.joints.extend((p[1:] * DEG).tolist())
        message.speedRef.joints.joints.extend((v[1:] * DEG).tolist())
    if channel == TRACK or track_mode == "same":
        message.planned.externalJoints.joints.append(float(p[0] * MM))
        message.speedRef.externalJoints.joints.append(float(v[0] * MM))
    return message.SerializeToString()


def parse_sensor(data: bytes) -> SensorMessage:
    """An ``EgmSensor`` datagram (the mock controller's side); raises :class:`MessageError`."""
    message = _parsed(egm_pb2.EgmSensor, data, "MSGTYPE_CORRECTION")
    joints = speeds = track = track_speed = None
    planned, speed = message.planned, message.speedRef
    if planned.joints.joints:
        if len(planned.joints.joints) != 6:
            raise MessageError(f"EgmSensor: {len(planned.joints.joints)} joints")
        joints = _finite(planned.joints.joints, "planned") / DEG
        speeds = (_finite(speed.joints.joints, "speedRef") / DEG if len(speed.joints.joints) == 6
                  else np.zeros(6))
    if planned.externalJoints.joints:
        track = float(_finite(planned.externalJoints.joints[:1], "planned")[0]) / MM
        track_speed = (float(_finite(speed.externalJoints.joints[:1], "speedRef")[0]) / MM
                       if speed.externalJoints.joints else 0.0)
    return SensorMessage(message.header.seqno, message.header.tm, joints, track, speeds,
                         track_speed)


def robot_bytes(seq: int, tm_ms: int, feedback: np.ndarray, planned: np.ndarray, motors_on: bool,
                mci_state: str, rapid_state: str, time_s: float, channel: str = ROBOT,
                track_mode: str = "same", utilization: float | None = None) -> bytes:
    """The ``EgmRobot`` a controller sends (the mock controller's side): feedback and
    planned are the seven SI axes."""
    message = egm_pb2.EgmRobot()
    header = message.header
    header.seqno = seq & 0xFFFFFFFF
    header.tm = tm_ms & 0xFFFFFFFF
    header.mtype = egm_pb2.EgmHeader.MSGTYPE_DATA
    f, p = np.asarray(feedback, float), np.asarray(planned, float)
    for container, values in ((message.feedBack, f), (message.planned, p)):
        if channel == ROBOT:
            container.joints.joints.extend((values[1:] * DEG).tolist())
        if channel == TRACK or track_mode == "same":
            container.externalJoints.joints.append(float(values[0] * MM))
    seconds = max(time_s, 0.0)
    message.feedBack.time.sec = int(seconds)
    message.feedBack.time.usec = int((seconds - int(seconds)) * 1e6)
    message.motorState.state = (egm_pb2.EgmMotorState.MOTORS_ON if motors_on
                                else egm_pb2.EgmMotorState.MOTORS_OFF)
    message.mciState.state = _MCI_CODE[mci_state]
    message.rapidExecState.state = _RAPID_CODE[rapid_state]
    message.mciConvergenceMet = True
    if utilization is not None:
        message.utilizationRate = utilization
    return message.SerializeToString()
