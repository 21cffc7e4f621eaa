"""Frame pacing: the same loop runs in real time at 60 Hz or as fast as possible.

In real time the deadlines are absolute (start + k·period), so lateness never accumulates into
drift: a late frame is followed by shorter waits until the schedule is met again. Late frames
are counted and reported, not hidden.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable


@dataclass(frozen=True, slots=True)
class PacingReport:
    """frames paced; late: frames that started more than ``tolerance`` after their deadline;
    worst_late: largest lateness [s]; wall: wall time from the start of the first frame to
    the start of the last [s], so that wall / (frames - 1) is the mean frame period."""

    frames: int
    late: int
    worst_late: float
    wall: float


class FrameClock:
    """Paces frames of ``period`` [s]; with ``realtime`` false, :meth:`wait` returns at once.

    tolerance: lateness [s] above which a frame counts as late. clock and sleep are
    injectable for tests (``time.monotonic`` / ``time.sleep`` by default).
    """

    def __init__(self, period: float, realtime: bool, tolerance: float = 0.002,
                 clock: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], None] = time.sleep):
        self.period = period
        self.realtime = realtime
        self.tolerance = tolerance
        self._clock = clock
        self._sleep = sleep
        self._start: float | None = None
        self._last = 0.0
        self._frames = 0
        self._late = 0
        self._worst = 0.0

    def wait(self) -> None:
        """Blocks until the next frame is due (real time), then counts it."""
        now = self._clock()
        if self._start is None:
            self._start = now
        if self.realtime:
            deadline = self._start + self._frames * self.period
            # Sleep coarsely, then yield in short slices for the last millisecond.
            while (remaining := deadline - self._clock()) > 0.0:
                self._sleep(remaining - 0.001 if remaining > 0.0015 else 0.0)
            lateness = self._clock() - deadline
            if lateness > self.tolerance:
                self._late += 1
                self._worst = max(self._worst, lateness)
        self._last = self._clock()
        self._frames += 1

    def report(self) -> PacingReport:
        wall = 0.0 if self._start is None else self._last - self._start
        return PacingReport(self._frames, self._late, self._worst, wall)
