"""Which EGM datagrams belong to the controller's session, and when a session starts anew.

Only datagrams from the configured controller address (and port, when one is configured)
are the controller's, and each channel is bound to the first sender heard on it: another
port on the controller's address is foreign until the bound one has been silent for
``PEER_SILENCE`` (a controller that restarted with a new port; that port is then a new
session). Within a session the controller numbers its messages one by one: one numbered at
or below the newest answered is a duplicate or overtaken (stale, not answered again) unless
``STALE_RUN`` such come in a row; a jump beyond ``SESSION_GAP`` either way, or such a run,
is a controller that started its numbering again: a new session.

A message is only judged here (:meth:`ControllerSessions.classify`); the bridge takes it
(:meth:`ControllerSessions.accept`) once it has checked that the robot can have sent it, so
a datagram it does not believe changes no session.
"""

from __future__ import annotations

import time

SESSION_GAP = 2500
"""A jump in the controller's sequence number beyond this (10 s of cycles), or back, is a
new controller session."""
STALE_RUN = 25
"""This many messages in a row numbered below one already answered (100 ms) mean the
controller's numbering started again."""
PEER_SILENCE = 1.0
"""A channel bound to a controller's port is taken over by another port of the controller's
address only after this long without a datagram from the bound one [s, monotonic clock] (a
controller that restarted with a new port). It is also the controller's communication
timeout (RAPID's ``\\CommTimeout``, the mock's ``comm_timeout_s``): a controller silent this long
has ended its EGM session and holds its robot where the last reference left it."""

SAME, STALE, RESTARTED, NEW_PORT = "same", "stale", "restarted", "new port"
"""What a datagram of the controller is to its channel's session: the next message; one
answered already; the first of a new numbering; the first from a new port (a new session)."""


class ControllerSessions:
    """The controller's session on each EGM channel, for a controller at ``address`` (and
    ``port``; 0: any port, the first heard binding each channel)."""

    def __init__(self, address: str, port: int = 0):
        self.address, self.port = address, port
        self._peers: dict[str, tuple[str, int]] = {}
        self._heard: dict[str, float] = {}
        self._seq: dict[str, int] = {}
        self._stale_run = 0

    def belongs(self, channel: str, address: tuple[str, int]) -> bool:
        """Whether a datagram from ``address`` may be the channel's controller: its address
        (and port, if configured), and the port the channel is bound to unless that one has
        been silent for PEER_SILENCE."""
        if address[0] != self.address:
            return False
        if self.port and address[1] != self.port:
            return False
        bound = self._peers.get(channel)
        # A bound channel has been heard from: binding and hearing happen together.
        return (bound is None or bound == address
                or time.monotonic() - self._heard[channel] > PEER_SILENCE)

    def classify(self, channel: str, address: tuple[str, int], seqno: int) -> str:
        """What a decoded message numbered ``seqno`` from ``address`` (one that
        :meth:`belongs`) would be to its channel: SAME, STALE, RESTARTED or NEW_PORT. Nothing
        is taken until :meth:`accept` (the bridge first checks that the robot can have sent
        it), except the count of stale messages in a row."""
        if self._peers.get(channel) != address and channel in self._peers:
            return NEW_PORT
        previous = self._seq.get(channel)
        if previous is not None and 0 <= previous - seqno < SESSION_GAP:
            self._stale_run += 1
            if self._stale_run <= STALE_RUN:
                return STALE  # answered already: answering it again would play a cycle twice
            return RESTARTED  # old numbers for this long: a controller that restarted
        if previous is not None and not 0 < seqno - previous < SESSION_GAP:
            return RESTARTED
        return SAME

    def accept(self, channel: str, address: tuple[str, int], seqno: int) -> None:
        """Takes a message :meth:`classify` judged, and the bridge believed: the channel is
        bound to ``address`` and numbered from ``seqno``."""
        self._stale_run = 0
        self._peers[channel] = address
        self._heard[channel] = time.monotonic()
        self._seq[channel] = seqno

    def last(self, channel: str) -> tuple[float, int] | None:
        """When [s, monotonic] the channel last took a message, and its number (None before
        the first)."""
        if channel not in self._seq:
            return None
        return self._heard[channel], self._seq[channel]
