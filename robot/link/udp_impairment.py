"""A UDP impairment proxy between the controller and the bridge, for hardware-in-the-loop
tests: packet loss, delay with jitter, reordering and duplication, in both directions,
reproducible from a seed.

The controller sends to the proxy's port; the proxy forwards to the bridge from a socket of
its own and sends the bridge's replies back to the controller.
"""

from __future__ import annotations

import heapq
import itertools
import random
import select
import socket
import threading
import time
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Impairment:
    """loss, reorder, duplicate: probabilities per datagram; delay and jitter [s]: every
    datagram waits delay + uniform(0, jitter); a reordered one waits ``reorder_delay`` more,
    so that the next overtakes it."""

    loss: float = 0.0
    delay: float = 0.0
    jitter: float = 0.0
    reorder: float = 0.0
    reorder_delay: float = 0.006
    duplicate: float = 0.0
    seed: int = 1


class UdpImpairment:
    def __init__(self, listen: tuple[str, int], target: tuple[str, int], impairment: Impairment):
        self.impairment = impairment
        self.target = target
        self._front = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._front.bind(listen)
        self._back = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._back.bind((target[0], 0))
        self.address = self._front.getsockname()
        self._random = random.Random(impairment.seed)
        self._queue: list[tuple[float, int, socket.socket, bytes, tuple]] = []
        self._order = itertools.count()
        self._client: tuple | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="udp-impairment", daemon=True)
        self.counts = {"forwarded": 0, "lost": 0, "duplicated": 0, "reordered": 0}

    @property
    def back_port(self) -> int:
        """The port the proxy forwards to the bridge from."""
        return self._back.getsockname()[1]

    def start(self) -> None:
        self._thread.start()

    def close(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)
        self._front.close()
        self._back.close()

    def _schedule(self, sock: socket.socket, data: bytes, address: tuple) -> None:
        imp, rng = self.impairment, self._random
        if rng.random() < imp.loss:
            self.counts["lost"] += 1
            return
        copies = 2 if rng.random() < imp.duplicate else 1
        self.counts["duplicated"] += copies - 1
        now = time.monotonic()
        for _ in range(copies):
            wait = imp.delay + rng.uniform(0.0, imp.jitter)
            if rng.random() < imp.reorder:
                wait += imp.reorder_delay
                self.counts["reordered"] += 1
            heapq.heappush(self._queue, (now + wait, next(self._order), sock, data, address))

    def _run(self) -> None:
        while not self._stop.is_set():
            now = time.monotonic()
            while self._queue and self._queue[0][0] <= now:
                _, _, sock, data, address = heapq.heappop(self._queue)
                try:
                    sock.sendto(data, address)
                    self.counts["forwarded"] += 1
                except OSError:
                    pass
            timeout = 0.05 if not self._queue else max(0.0, self._queue[0][0] - time.monotonic())
            readable, _, _ = select.select([self._front, self._back], [], [], timeout)
            for sock in readable:
                try:
                    data, address = sock.recvfrom(65535)
                except OSError:
                    continue
                if sock is self._front:
                    self._client = address
                    self._schedule(self._back, data, self.target)
                elif self._client is not None:
                    self._schedule(self._front, data, self._client)
