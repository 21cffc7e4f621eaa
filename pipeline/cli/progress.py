"""A one-line progress bar on standard error for long offline work.

It draws only when standard error is a terminal (or when forced), at most ``hz`` times a
second, so that a script capturing the output gets no control characters.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO


class ProgressBar:
    """Progress toward ``total`` units (for a flight: simulated seconds).

    label: shown before the bar. stream: where to draw (stderr). enabled: None to draw only
    on a terminal. hz: redraws per second at most.
    """

    def __init__(self, total: float, label: str, stream: TextIO | None = None,
                 enabled: bool | None = None, hz: float = 8.0, width: int = 30):
        self.total = max(total, 1e-9)
        self.label = label
        self.stream = stream or sys.stderr
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self._interval = 1.0 / hz
        self._next = 0.0
        self._width = width
        self._drawn = False

    def update(self, done: float, note: str = "") -> None:
        if not self.enabled:
            return
        now = time.monotonic()
        if now < self._next:
            return
        self._next = now + self._interval
        fraction = min(max(done / self.total, 0.0), 1.0)
        filled = int(round(fraction * self._width))
        bar = "#" * filled + "-" * (self._width - filled)
        self.stream.write(f"\r{self.label} [{bar}] {fraction * 100:5.1f}%  {note:<24.24}")
        self.stream.flush()
        self._drawn = True

    def close(self) -> None:
        if self._drawn:
            self.stream.write("\r\033[K")
            self.stream.flush()
            self._drawn = False
