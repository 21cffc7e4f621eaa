"""JointCommandPublisher: the one way robocue puts joint commands on the link.

Every producer of commands (``run``, ``live``, ``motion``, ``publish-joints``, the
benchmarks) publishes through it, so each gets the same wire form, its own sequence of
numbers (the bridge refuses a number it has seen or passed) and a source name of its own
(the bridge starts a new sequence when the source changes).
"""

from __future__ import annotations

import itertools
import os
import socket
import time

import zenoh

from robot.joint_command import JointCommand
from robot.link.messages import Stamper, encode_joint_command
from robot.link.zenoh_session import Keys

_instances = itertools.count(1)


def source_name(role: str) -> str:
    """A publisher instance's name: role, host, process, start time [ms] and the instance's
    number in its process (two publishers started within a millisecond differ)."""
    return (f"{role}-{socket.gethostname()}-{os.getpid()}-{time.time_ns() // 1_000_000}"
            f"-{next(_instances)}")


class JointCommandPublisher:
    """Publishes :class:`JointCommand` values on the joint-command key of ``keys``.

    lossless: block when the link is congested (offline runs, where the controller waits for
    every command) instead of dropping (live, where a late command is worth less than the
    next frame's).
    """

    def __init__(self, session: zenoh.Session, keys: Keys, role: str, lossless: bool = False):
        congestion = (zenoh.CongestionControl.BLOCK if lossless
                      else zenoh.CongestionControl.DROP)
        self._publisher = session.declare_publisher(keys.joint_command, express=True,
                                                    congestion_control=congestion)
        self._stamper = Stamper()
        self.source = source_name(role)

    def put(self, command: JointCommand) -> None:
        self._publisher.put(encode_joint_command(command, self._stamper, self.source))

    def undeclare(self) -> None:
        """Undeclares the publisher, as a Zenoh entity is undeclared (the session stays
        open; :func:`robot.link.zenoh_session.close_session` takes it too); a second call
        does nothing."""
        if self._publisher is not None:
            self._publisher.undeclare()
            self._publisher = None
