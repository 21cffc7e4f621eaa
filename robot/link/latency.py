"""A fixed-bin latency histogram: constant cost per sample, percentiles of a whole run.

Bins of 5 µs up to 50 ms (larger values land in the last bin; the maximum is kept exactly).
"""

from __future__ import annotations

import numpy as np

BIN = 5e-6
BINS = 10_000


class LatencyHistogram:
    def __init__(self) -> None:
        self.counts = np.zeros(BINS, dtype=np.int64)
        self.maximum = 0.0
        self.total = 0

    def add(self, seconds: float) -> None:
        index = int(seconds / BIN)
        self.counts[min(max(index, 0), BINS - 1)] += 1
        self.total += 1
        if seconds > self.maximum:
            self.maximum = seconds

    def percentile(self, q: float) -> float:
        """The q-th percentile [s] (upper edge of its bin); 0 without samples."""
        if self.total == 0:
            return 0.0
        rank = q / 100 * self.total
        index = int(np.searchsorted(np.cumsum(self.counts), max(rank, 1)))
        return (index + 1) * BIN

    def summary(self) -> tuple[float, float, float]:
        """(p50, p99, max) [s]."""
        return self.percentile(50), self.percentile(99), self.maximum
