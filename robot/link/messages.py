"""robocue's messages over Zenoh: the schema in ``robot/proto/link.proto`` (version 1), with
sequence numbers and send times, and the checks a receiver makes before trusting one.

Joint commands convert to and from :class:`robot.motion.trajectory.JointCommand`; the status and
control messages are used as the generated protobuf classes (they only carry counters and
names). Anything that fails to decode, has another schema or carries non-finite or
misshapen values raises :class:`MessageError`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import TypeVar

import numpy as np
from google.protobuf.message import DecodeError, Message

from robot.errors import MessageError, RefusedCommand
from robot.joint_command import JointCommand
from robot.proto import link_pb2

SCHEMA = 1
AXES = 7
MAX_SETPOINTS = 1000
"""A joint command carries at most this many setpoints (4 s on a 4 ms grid)."""

JointState = link_pb2.JointState
BridgeStatus = link_pb2.BridgeStatus
ControllerStatus = link_pb2.ControllerStatus
MockControl = link_pb2.MockControl
AircraftState = link_pb2.AircraftState
PilotControls = link_pb2.PilotControls

M = TypeVar("M", bound=Message)


class Stamper:
    """Sequence numbers (one more per message) and send times for one publisher."""

    def __init__(self) -> None:
        self.seq = 0

    def stamp(self, message: M) -> M:
        self.seq += 1
        message.schema = SCHEMA
        message.seq = self.seq
        message.sent_ns = time.time_ns()
        return message


@dataclass(frozen=True, slots=True)
class ReceivedCommand:
    """A joint command as it came off the wire: seq, sent_ns and source as the publisher
    stamped them."""

    command: JointCommand
    seq: int
    sent_ns: int
    source: str


def encode_joint_command(command: JointCommand, stamper: Stamper, source: str) -> bytes:
    message = stamper.stamp(link_pb2.JointCommand())
    message.source = source
    message.t = command.t
    message.cycle = command.cycle
    message.axes = AXES
    message.positions.extend(np.asarray(command.positions, float).ravel().tolist())
    message.velocities.extend(np.asarray(command.velocities, float).ravel().tolist())
    return message.SerializeToString()


def decode(kind: type[M], data: bytes) -> M:
    """A message of ``kind`` (one of the link_pb2 classes) from bytes, schema checked."""
    message = kind()
    try:
        message.ParseFromString(data)
    except (DecodeError, RuntimeError, ValueError) as exc:
        raise MessageError(f"{kind.__name__}: cannot decode: {exc}") from None
    if message.schema != SCHEMA:
        raise MessageError(f"{kind.__name__}: schema {message.schema}, expected {SCHEMA}")
    return message


def decode_joint_command(data: bytes) -> ReceivedCommand:
    message = decode(link_pb2.JointCommand, data)
    if message.axes != AXES:
        raise MessageError(f"JointCommand: {message.axes} axes, expected {AXES}")
    n = len(message.positions)
    if n == 0 or n % AXES or n != len(message.velocities) or n > MAX_SETPOINTS * AXES:
        raise MessageError(f"JointCommand: {n} positions and {len(message.velocities)} velocities "
                           f"do not make whole setpoints of {AXES} axes")
    if not (math.isfinite(message.t) and math.isfinite(message.cycle) and 0 < message.cycle < 1):
        raise MessageError(f"JointCommand: bad time {message.t} or cycle {message.cycle}")
    positions = np.array(message.positions).reshape(-1, AXES)
    velocities = np.array(message.velocities).reshape(-1, AXES)
    if not (np.isfinite(positions).all() and np.isfinite(velocities).all()):
        raise RefusedCommand("JointCommand: non-finite setpoint", message.source, message.seq)
    command = JointCommand(message.t, message.cycle, positions, velocities, np.zeros_like(positions))
    return ReceivedCommand(command, message.seq, message.sent_ns, message.source)


_STATE_VECTORS = (("specific_force", ("fx", "fy", "fz")), ("angular_velocity", ("p", "q", "r")),
                  ("angular_acceleration", ("pdot", "qdot", "rdot")),
                  ("attitude", ("phi", "theta", "psi")))
_STATE_SCALARS = ("t", "lat", "lon", "alt_msl", "alt_agl", "climb_rate", "airspeed",
                  "groundspeed", "mach", "nz")


def encode_aircraft_state(sample, stamper: Stamper) -> bytes:
    """An :class:`aircraft.sample.AircraftSample` as an AircraftState message."""
    message = stamper.stamp(link_pb2.AircraftState())
    for field_name, names in _STATE_VECTORS:
        getattr(message, field_name).extend(float(getattr(sample, n)) for n in names)
    for name in _STATE_SCALARS:
        setattr(message, name, float(getattr(sample, name)))
    message.wow = bool(sample.wow)
    message.phase = sample.phase.value
    return message.SerializeToString()


def decode_aircraft_state(data: bytes):
    """An AircraftSample from an AircraftState message (non-finite values are kept: the
    cueing stage's input guard is there for them, except in ``t``, which orders the frames
    before any stage sees them); malformed ones raise MessageError."""
    from aircraft.sample import AircraftSample, FlightPhase

    message = decode(link_pb2.AircraftState, data)
    if not math.isfinite(message.t):
        raise MessageError(f"AircraftState: non-finite t ({message.t})")
    values = {}
    for field_name, names in _STATE_VECTORS:
        vector = list(getattr(message, field_name))
        if len(vector) != 3:
            raise MessageError(f"AircraftState: {field_name} has {len(vector)} values, expected 3")
        values.update(zip(names, vector, strict=True))
    for name in _STATE_SCALARS:
        values[name] = getattr(message, name)
    try:
        phase = FlightPhase(message.phase)
    except ValueError:
        raise MessageError(f"AircraftState: unknown phase '{message.phase}'") from None
    return AircraftSample(**values, wow=message.wow, phase=phase)
