"""Which controller datagrams the bridge believes: the controller's session on each channel
(:mod:`robot.link.egm_session`) and what its robot can have done
(:mod:`robot.link.feedback_check`), judged before anything is answered, taken or published.

:meth:`Admission.judge` says what a datagram is: dropped (foreign, malformed, stale or
implausible, with the counter it counts in) or believed, with the session it belongs to;
:meth:`Admission.accept` takes a believed one. A sender not believed is said once (an event)
until one is; a controller whose robot was moved between two sessions is believed after
:data:`RESYNC_CYCLES` steady messages (a sender on the controller's address and port: with
``controller_port`` 0, any port of that address, so a link on a shared host names it).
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

RESYNC_CYCLES = 50
"""A controller back after its timeout whose robot is not where the last session left it
(moved by its own program or jogged between the EGM sessions) is believed once it has sent
this many messages in a row, each within a cycle's reach of the last, from one port (0.2 s:
within its own communication timeout, which it would hit unanswered for longer)."""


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
        self._said: set[tuple[str, tuple[str, int]]] = set()
        self._candidate: dict[str, tuple[tuple[str, int], np.ndarray, float, int]] = {}
        """Per silent channel, the sender of the last implausible message: its address, the
        axes it reported, when [s, monotonic], and how many such in a row."""
        self._moved: tuple[str, tuple[str, int]] | None = None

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
        axes = reported(channel, message)
        problem = self.check.problem(axes, known, sent, elapsed, silent)
        if problem is not None and silent and self._streams_steadily(channel, address, axes):
            problem = None  # the robot was moved between the sessions (see RESYNC_CYCLES)
            self._moved = (channel, address)
        if problem is not None:
            event = ""
            if (channel, address) not in self._said:  # once a sender until one is believed
                self._said.add((channel, address))
                event = (f"EGM from port {address[1]} on {channel} not believed ({kind}): "
                         f"{problem}")
            return Judged("dropped_implausible", event, controller=True)
        return Judged(controller=True, message=message, kind=kind, seqno=seqno, silent=silent)

    def _streams_steadily(self, channel: str, address: tuple[str, int],
                          axes: np.ndarray) -> bool:
        """Whether ``address`` has now sent RESYNC_CYCLES messages in a row on ``channel``,
        each within a cycle's reach of the last, while the channel was silent."""
        now = time.monotonic()
        last = self._candidate.get(channel)
        steady = (last is not None and last[0] == address
                  and self.check.problem(axes, last[1], None, now - last[2], False) is None)
        count = last[3] + 1 if steady else 1
        self._candidate[channel] = (address, axes, now, count)
        return count >= RESYNC_CYCLES

    def accept(self, channel: str, address: tuple[str, int], judged: Judged) -> None:
        self.sessions.accept(channel, address, judged.seqno)
        self._candidate.pop(channel, None)
        self._said = {said for said in self._said if said[0] != channel}

    def moved(self) -> tuple[str, tuple[str, int]] | None:
        """The channel and sender last believed after streaming steadily away from where the
        robot was left (taken once: None after)."""
        moved, self._moved = self._moved, None
        return moved

    def last_heard(self, channel: str) -> float | None:
        """When [s, monotonic] the channel last took a message (None before the first)."""
        last = self.sessions.last(channel)
        return None if last is None else last[0]
