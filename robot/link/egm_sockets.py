"""The bridge's UDP sockets: per EGM channel, one that hears everyone and, once the
channel's controller is known, one connected to it that hears the controller alone.

Both are bound to the channel's port (``SO_REUSEPORT``: another user's socket cannot bind
it, but a process of the bridge's own user could, and take datagrams meant for the bridge:
run the bridge as a user of its own on a shared host); the kernel hands a datagram to the
connected socket when it comes from the peer it is connected to, to the other otherwise.
The controller's datagrams therefore never queue behind anyone else's:
:meth:`ChannelSockets.wait` gives the connected sockets first, and the shared ones only when
their last batch did not fill (:data:`FOREIGN_BATCH`) or half a cycle after it did, so a
flood neither delays a reply by more than a batch nor takes the CPU (the kernel drops what
overflows the shared socket's buffer).
"""

from __future__ import annotations

import select
import socket
import struct
import time

from robot.errors import RobotError

SO_TIMESTAMPNS = getattr(socket, "SO_TIMESTAMPNS", 35)
_TIMESPEC = struct.Struct("@qq")
FOREIGN_BATCH = 16
"""Datagrams read from a shared socket (anyone but the bound controller) between two looks
at the controller's own."""


def udp_server(address: str, port: int, peer: tuple[str, int] | None = None) -> socket.socket:
    """A non-blocking UDP socket on ``address``:``port`` with kernel receive timestamps; with
    ``peer``, connected to it."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEPORT, 1)
        sock.bind((address, port))
        if peer is not None:
            sock.connect(peer)
    except OSError as exc:
        sock.close()
        raise RobotError(f"cannot listen for EGM on {address}:{port}: {exc.strerror}") from None
    sock.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMPNS, 1)
    sock.setblocking(False)
    return sock


def receive(sock: socket.socket) -> tuple[bytes, tuple[str, int], int] | None:
    """The next datagram waiting on ``sock``: its bytes, sender and the kernel's receipt
    time [ns, the wall clock] (the read's time if the kernel gave none); None if none waits."""
    try:
        data, ancillary, _, address = sock.recvmsg(65535, 64)
    except (BlockingIOError, InterruptedError):
        return None
    except OSError:
        return None
    for level, kind, payload in ancillary:
        if level == socket.SOL_SOCKET and kind == SO_TIMESTAMPNS and len(payload) >= 16:
            seconds, nanoseconds = _TIMESPEC.unpack_from(payload)
            return data, address, seconds * 1_000_000_000 + nanoseconds
    return data, address, time.time_ns()


class ChannelSockets:
    """The sockets of the bridge's EGM channels (``cycle``: the controller's cycle [s])."""

    def __init__(self, cycle: float):
        self.cycle = cycle
        self.shared: dict[str, socket.socket] = {}
        """Per channel, the socket that hears everyone (replies leave from it)."""
        self._bound: dict[str, socket.socket] = {}
        self._bound_to: dict[str, tuple[str, int]] = {}
        self._listen_after = 0.0
        self._channel_of: dict[socket.socket, str] = {}
        """Every socket's channel (kept as sockets are opened and bound: the cycle reads it)."""
        self._bound_socks: list[socket.socket] = []
        self._shared_socks: list[socket.socket] = []

    def open(self, channel: str, address: str, port: int) -> None:
        self.shared[channel] = udp_server(address, port)
        self._index()

    def _index(self) -> None:
        self._channel_of = {sock: channel for channel, sock in
                            (*self.shared.items(), *self._bound.items())}
        self._bound_socks, self._shared_socks = [*self._bound.values()], [*self.shared.values()]

    def bind(self, channel: str, peer: tuple[str, int]) -> None:
        """The channel's controller is ``peer``: heard on a socket connected to it (made, or
        moved to a new port)."""
        if self._bound_to.get(channel) == peer:
            return
        old = self._bound.pop(channel, None)
        if old is not None:
            old.close()
        own = self.shared[channel].getsockname()
        self._bound[channel] = udp_server(own[0], own[1], peer)
        self._bound_to[channel] = peer
        self._index()

    def wait(self, timeout: float) -> tuple[list[tuple[socket.socket, str]],
                                            list[tuple[socket.socket, str]]]:
        """Waits up to ``timeout`` [s]; the readable connected sockets and the readable shared
        ones (each with its channel), the shared ones only once their pause is over."""
        now = time.monotonic()
        listening = now >= self._listen_after
        wait = timeout if listening else max(min(self._listen_after - now, timeout), 0.0)
        watched = self._bound_socks + self._shared_socks if listening else self._bound_socks
        readable, _, _ = select.select(watched, [], [], wait)
        bound = [(s, self._channel_of[s]) for s in readable if s in self._bound_socks]
        shared = [(s, self._channel_of[s]) for s in readable if s not in self._bound_socks]
        return bound, shared

    def pause_shared(self) -> None:
        """A shared socket filled its batch: the shared ones wait half a cycle."""
        self._listen_after = time.monotonic() + self.cycle / 2

    def send(self, channel: str, data: bytes, address: tuple[str, int]) -> bool:
        try:
            self.shared[channel].sendto(data, address)
        except OSError:
            return False
        return True

    def close(self) -> None:
        for sock in (*self._bound.values(), *self.shared.values()):
            sock.close()
        self._bound.clear()
        self._bound_to.clear()
        self.shared.clear()
        self._index()
