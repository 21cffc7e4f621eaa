"""What the view shows over time: frame times, the axes, the sensed signals, and the
clearance to the closest object. A replay's timeline is whole from the start; a live one
grows as frames arrive (appended from the flight's thread, read from the view's: one lock,
arrays grown by doubling, so an append costs microseconds)."""

from __future__ import annotations

import threading

import numpy as np


class Timeline:
    """Frames of t [s], axes (7: track [m], joints [rad]), sensed aircraft and simulator (6
    each, the vestibular models' units); clearance samples (t [s], distance [m]) beside."""

    def __init__(self, capacity: int = 4096):
        self._lock = threading.Lock()
        self._n = 0
        self._t = np.empty(capacity)
        self._rows = np.empty((capacity, 19))  # axes 7, sensed aircraft 6, simulator 6
        self._clearance: list[tuple[float, float]] = []

    @classmethod
    def of(cls, t: np.ndarray, axes: np.ndarray, sensed_aircraft: np.ndarray,
           sensed_simulator: np.ndarray) -> "Timeline":
        timeline = cls(max(len(t), 1))
        timeline._n = len(t)
        timeline._t[: len(t)] = t
        timeline._rows[: len(t)] = np.column_stack((axes, sensed_aircraft, sensed_simulator))
        return timeline

    def append(self, t: float, axes, sensed_aircraft, sensed_simulator) -> None:
        with self._lock:
            if self._n == len(self._t):
                self._t = np.concatenate((self._t, np.empty(len(self._t))))
                self._rows = np.concatenate((self._rows, np.empty_like(self._rows)))
            self._t[self._n] = t
            row = self._rows[self._n]
            row[:7], row[7:13], row[13:] = axes, sensed_aircraft, sensed_simulator
            self._n += 1

    def add_clearance(self, t: float, distance: float) -> None:
        with self._lock:
            self._clearance.append((t, distance))

    def __len__(self) -> int:
        return self._n

    def window(self, t0: float, t1: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(t (N,), rows (N, 19): axes, sensed aircraft, sensed simulator; clearance (M, 2))
        of the frames from ``t0`` to ``t1`` [s], as of now (copies)."""
        with self._lock:
            t = self._t[: self._n]
            a, b = np.searchsorted(t, t0), np.searchsorted(t, t1, side="right")
            clearance = np.array(self._clearance, dtype=float).reshape(-1, 2)
            inside = (clearance[:, 0] >= t0) & (clearance[:, 0] <= t1)
            return t[a:b].copy(), self._rows[a:b].copy(), clearance[inside]

    def span(self) -> tuple[float, float]:
        with self._lock:
            if not self._n:
                return 0.0, 0.0
            return float(self._t[0]), float(self._t[self._n - 1])

    def axes_at(self, t: float) -> np.ndarray | None:
        """The axes of the last frame at or before ``t`` (the first frame's before it)."""
        with self._lock:
            if not self._n:
                return None
            k = int(np.searchsorted(self._t[: self._n], t, side="right")) - 1
            return self._rows[max(k, 0), :7].copy()
