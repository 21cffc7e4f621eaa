"""LinkService: the life cycle the EGM bridge and the mock controller share.

:meth:`LinkService.start` opens what the service needs (its UDP sockets, one per EGM
channel, and its Zenoh session with the publishers and subscribers on it: the subclass's
:meth:`_open`) and then serves on one thread of its own (the subclass's :meth:`_serve`, which
runs until :attr:`_stop` is set). :meth:`LinkService.close` stops the thread and releases
every socket and the session; it is safe after a start that failed half-way and when called
twice.
"""

from __future__ import annotations

import socket
import threading

import zenoh

from robot.link.zenoh_session import close_session


class LinkService:
    """A service of the link with sockets, a Zenoh session and one serving thread."""

    thread_name = "link-service"

    def __init__(self) -> None:
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._sockets: dict[str, socket.socket] = {}
        """The UDP socket of each EGM channel, by channel name."""
        self._session: zenoh.Session | None = None
        self._entities: list = []
        """The publishers and subscribers declared on the session."""

    def _open(self) -> None:
        """Opens the sockets and the session (an error leaves what was opened to close)."""
        raise NotImplementedError

    def _serve(self) -> None:
        """The serving loop, until ``self._stop`` is set."""
        raise NotImplementedError

    def start(self) -> None:
        try:
            self._open()
        except BaseException:
            self.close()
            raise
        self._thread = threading.Thread(target=self._serve, name=self.thread_name, daemon=True)
        self._thread.start()

    def wind_down(self, timeout: float = 5.0) -> bool:
        """Before :meth:`close`, when the service is asked to stop: what must end first (the
        bridge brings the robot to rest); True when it did within ``timeout`` [s]."""
        return True

    @property
    def serving(self) -> bool:
        """Whether the serving thread is running (started and not ended)."""
        return self._thread is not None and self._thread.is_alive()

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        for sock in self._sockets.values():
            sock.close()
        self._sockets.clear()
        if self._session is not None:
            close_session(self._session, self._entities)
            self._session, self._entities = None, []
