"""EGM on the wire: what the bridge sends decodes field by field as docs/reference/egm.md says,
and bytes assembled by hand from that table decode in the bridge."""

import math
import struct
import subprocess
import sys

import numpy as np
import pytest

from robot.errors import MessageError
from robot.link.egm import TRACK, parse_robot, parse_sensor, robot_bytes, sensor_bytes
from robot.proto import egm_pb2

Q = np.array([0.512, 0.1, -0.2, 0.3, -0.4, 0.5, -0.6])
V = np.array([0.25, 0.01, -0.02, 0.03, -0.04, 0.05, -0.06])


def test_sensor_message_fields_track_in_the_robot_channel():
    message = egm_pb2.EgmSensor.FromString(sensor_bytes(7, 1234, Q, V))
    assert message.header.seqno == 7 and message.header.tm == 1234
    assert message.header.mtype == egm_pb2.EgmHeader.MSGTYPE_CORRECTION == 3
    assert list(message.planned.joints.joints) == pytest.approx(np.degrees(Q[1:]))
    assert list(message.planned.externalJoints.joints) == pytest.approx([512.0])  # mm
    assert list(message.speedRef.joints.joints) == pytest.approx(np.degrees(V[1:]))  # deg/s
    assert list(message.speedRef.externalJoints.joints) == pytest.approx([250.0])  # mm/s


def test_sensor_messages_with_the_track_on_its_own_channel():
    robot = egm_pb2.EgmSensor.FromString(sensor_bytes(1, 0, Q, V, track_mode="own"))
    assert len(robot.planned.joints.joints) == 6 and not robot.planned.externalJoints.joints
    track = egm_pb2.EgmSensor.FromString(sensor_bytes(1, 0, Q, V, TRACK, "own"))
    assert not track.planned.joints.joints
    assert list(track.planned.externalJoints.joints) == pytest.approx([512.0])


def _varint(value: int) -> bytes:
    out = bytearray()
    while True:
        byte = value & 0x7F
        value >>= 7
        out.append(byte | (0x80 if value else 0))
        if not value:
            return bytes(out)


def _field(number: int, wire: int, payload: bytes) -> bytes:
    return _varint(number << 3 | wire) + payload


def _nested(number: int, body: bytes) -> bytes:
    return _field(number, 2, _varint(len(body)) + body)


def _double(number: int, value: float) -> bytes:
    return _field(number, 1, struct.pack("<d", value))


def test_hand_assembled_egm_robot_decodes_in_the_bridge():
    header = (_field(1, 0, _varint(42)) + _field(2, 0, _varint(9000))
              + _field(3, 0, _varint(2)))  # seqno, tm, MSGTYPE_DATA
    joints = b"".join(_double(1, v) for v in (10.0, -20.0, 30.0, -40.0, 50.0, -60.0))
    external = _double(1, 750.0)  # the track, mm
    clock = _field(1, 0, _varint(12)) + _field(2, 0, _varint(500000))
    feedback = _nested(1, joints) + _nested(3, external) + _nested(4, clock)
    data = (_nested(1, header) + _nested(2, feedback) + _nested(3, _nested(1, joints))
            + _nested(4, _field(1, 0, _varint(1)))  # motors on
            + _nested(5, _field(1, 0, _varint(3)))  # MCI running
            + _nested(8, _field(1, 0, _varint(2)))  # RAPID running
            + _double(10, 55.5))  # utilization [%]
    message = parse_robot(data)
    assert message.seq == 42 and message.tm_ms == 9000
    assert np.degrees(message.joints) == pytest.approx([10, -20, 30, -40, 50, -60])
    assert message.track == pytest.approx(0.75)
    assert message.time == pytest.approx(12.5)
    assert message.motors_on and message.mci_state == "running" and message.rapid_state == "running"
    assert message.utilization == pytest.approx(55.5)


def test_robot_message_round_trip_and_state_fields():
    data = robot_bytes(3, 40, Q, Q, False, "error", "stopped", 1.25)
    message = egm_pb2.EgmRobot.FromString(data)
    assert message.motorState.state == egm_pb2.EgmMotorState.MOTORS_OFF
    assert message.mciState.state == egm_pb2.EgmMCIState.MCI_ERROR
    assert message.rapidExecState.state == egm_pb2.EgmRapidCtrlExecState.RAPID_STOPPED
    parsed = parse_robot(data)
    assert parsed.joints == pytest.approx(Q[1:]) and parsed.track == pytest.approx(Q[0])
    sensor = parse_sensor(sensor_bytes(1, 2, Q, V))
    assert sensor.joints == pytest.approx(Q[1:]) and sensor.track_speed == pytest.approx(V[0])


@pytest.mark.parametrize("data", [
    b"", b"\xff\xff\xff", b"not protobuf at all", sensor_bytes(1, 0, Q, V),  # wrong message type
    robot_bytes(1, 0, Q, Q, True, "running", "running", 0.0)[:-7],  # truncated
])
def test_anything_but_an_egm_robot_is_refused(data):
    with pytest.raises(MessageError):
        parse_robot(data)


def test_non_finite_feedback_is_refused():
    bad = Q.copy()
    bad[3] = math.nan
    with pytest.raises(MessageError):
        parse_robot(robot_bytes(1, 0, bad, Q, True, "running", "running", 0.0))


def test_generated_modules_match_the_proto_files(tmp_path):
    """The committed *_pb2.py are what protoc makes of the committed .proto files."""
    from pathlib import Path

    proto = Path(__file__).resolve().parents[3] / "robot" / "proto"
    subprocess.run([sys.executable, "-m", "grpc_tools.protoc", f"--proto_path={proto}",
                    f"--python_out={tmp_path}", str(proto / "egm.proto"), str(proto / "link.proto")],
                   check=True)
    for name in ("egm_pb2.py", "link_pb2.py"):
        assert (tmp_path / name).read_text() == (proto / name).read_text(), name
