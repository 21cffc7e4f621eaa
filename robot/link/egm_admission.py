"""Which controller datagrams the bridge believes: the controller's session on each channel
(:mod:`robot.link.egm_session`) and what its robot can have done
(:mod:`robot.link.feedback_check`), judged before anything is answered, taken or published.

:meth:`Admission.judge` says what a datagram is: dropped (foreign, malformed, stale or
implausible, with the counter it counts in) or believed, with the session it belongs to;
:meth:`Admission.accept` takes a believed one.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from robot.cell import Cell
from robot.errors import MessageError
from robot.link import egm_session
from robot.link.config import EgmSettings
from robot.link.egm import ControllerMessage, decode_robot, robot_values
from robot.link.egm_session import SAME, STALE, ControllerSessions
from robot.link.feedback_check import FeedbackCheck, reported


@dataclass(frozen=True, slots=True)
class Judged:
    """What one datagram is. ``dropped``: the counter it counts in ("" when believed);
    ``event``: what to record of it ("" for nothing); ``controller``: it decoded as the
    controller's message (counted as one); believed: its ``message``, its session ``kind``
    (SAME, RESTARTED or NEW_PORT), its number, and whether the channel had been ``silent``
    beyond the controller's timeout."""

    dropped: str = ""
    event: str = ""
    controller: bool = False
    message: ControllerMessage | None = None
    kind: str = SAME
    seqno: int = 0
    silent: bool = False


class Admission:
    """The bridge's judgement of the controller's datagrams for ``cell`` under ``egm``."""

    def __init__(self, egm: EgmSettings, cell: Cell, speed_tolerance: float):
        self.sessions = ControllerSessions(egm.controller_address, egm.controller_port)
        self.check = FeedbackCheck(cell, speed_tolerance, egm.cycle)
        self._implausible = 0

    def silent(self, channel: str) -> bool:
        """Whether the channel has taken nothing for the controller's timeout (or ever)."""
        last = self.sessions.last(channel)
        return last is None or time.monotonic() - last[0] > egm_session.PEER_SILENCE

    def judge(self, channel: str, address: tuple[str, int], data: bytes, known: np.ndarray,
              sent: np.ndarray | None) -> Judged:
        """The datagram ``data`` from ``address`` on ``channel``, against the last verified
        feedback ``known`` (seven axes) and the last reference sent (None if none)."""
        if not self.sessions.belongs(channel, address):
            return Judged("dropped_foreign")
        try:
            decoded = decode_robot(data)
        except MessageError:
            return Judged("dropped_malformed")
        seqno = decoded.header.seqno
        kind = self.sessions.classify(channel, address, seqno)
        if kind == STALE:
            return Judged("dropped_stale", controller=True)
        try:
            message = robot_values(decoded)
        except MessageError:
            return Judged("dropped_malformed", controller=True)
        silent = self.silent(channel)
        last = self.sessions.last(channel)
        elapsed = 0.0 if last is None else time.monotonic() - last[0]
        problem = self.check.problem(reported(channel, message), known, sent, elapsed, silent)
        if problem is not None:
            self._implausible += 1
            event = ""
            if self._implausible == 1 or kind != SAME:
                event = f"EGM from port {address[1]} on {channel} not believed ({kind}): {problem}"
            return Judged("dropped_implausible", event, controller=True)
        return Judged(controller=True, message=message, kind=kind, seqno=seqno, silent=silent)

    def accept(self, channel: str, address: tuple[str, int], judged: Judged) -> None:
        self.sessions.accept(channel, address, judged.seqno)

    def last_heard(self, channel: str) -> float | None:
        """When [s, monotonic] the channel last took a message (None before the first)."""
        last = self.sessions.last(channel)
        return None if last is None else last[0]
