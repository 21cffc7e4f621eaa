"""Exceptions of the robot package."""

from __future__ import annotations


class RobotError(Exception):
    """Base of every error raised by the robot package."""


class CellConfigError(RobotError):
    """The cell description is malformed or out of range (names the file, key and line)."""


class UnreachablePose(RobotError):
    """No configuration inside the working limits reaches the requested pose.

    Attributes:
        position_error_mm: How far the closest configuration's frame is from the pose [mm].
        rotation_error_deg: Its rotation from the pose's [deg].
    """

    def __init__(self, position_error_mm: float, rotation_error_deg: float):
        self.position_error_mm = position_error_mm
        self.rotation_error_deg = rotation_error_deg
        super().__init__(f"pose not reachable: closest is {position_error_mm:.1f} mm and "
                         f"{rotation_error_deg:.2f} deg away")


class LinkConfigError(RobotError):
    """The link configuration (Zenoh, EGM, bridge, mock controller) is malformed or out of
    range (names the file, key and line)."""


class LinkProcessError(RobotError):
    """A process of the link (the bridge, the mock controller, a publisher) did not start,
    or ended while it was needed."""


class LinkTimeout(LinkProcessError):
    """The link's processes did not reach a state in time (names the state awaited and the
    last status of each)."""


class MessageError(RobotError):
    """A message from the network could not be decoded or carries values out of range."""


class RefusedCommand(MessageError):
    """A joint command that decoded but whose values are refused: ``source`` and ``seq`` as
    its publisher stamped them, so its number is not taken for a loss."""

    def __init__(self, message: str, source: str, seq: int):
        super().__init__(message)
        self.source = source
        self.seq = seq
