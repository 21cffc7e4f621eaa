"""Free loopback ports for the link's listeners (the bridge's Zenoh peer, its EGM sockets)."""

from __future__ import annotations

import random
import socket
from pathlib import Path

_EPHEMERAL = Path("/proc/sys/net/ipv4/ip_local_port_range")
_LOWEST = 10000
"""Ports below the system's ephemeral range start here."""
_RANDOM = random.SystemRandom()  # not the seeded module state: two test workers differ


def _ephemeral_start() -> int:
    try:
        return int(_EPHEMERAL.read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return 0


def free_port(kind: int = socket.SOCK_STREAM) -> int:
    """A loopback port free now, taken below the system's ephemeral range where it has one:
    a port the system hands out for outgoing connections (any process's Zenoh client, say)
    can be taken by one between this choice and the listener's bind."""
    top = _ephemeral_start()
    if top > _LOWEST + 1000:
        for port in _RANDOM.sample(range(_LOWEST, top), 64):
            with socket.socket(socket.AF_INET, kind) as sock:
                try:
                    sock.bind(("127.0.0.1", port))
                except OSError:
                    continue
                return port
    with socket.socket(socket.AF_INET, kind) as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]
