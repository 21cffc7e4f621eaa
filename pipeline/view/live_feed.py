"""A flight followed in the 3-D view from a process of its own.

The flight's process only writes each frame (time, axes, sensed signals: 20 numbers) into
a ring in shared memory and raises a counter; the view's process (:func:`serve`) reads what
is new twenty times a second into its page. Nothing of the view runs in the flight's
process: no thread of it can hold the interpreter's lock while the frame loop waits for it,
and the browser's work cannot delay a frame through it (measured with
``tools/bench_live.py``).
"""

from __future__ import annotations

import multiprocessing
import os
import sys
import time
from multiprocessing import shared_memory

import numpy as np

from pipeline.errors import ViewError
from robot.cell import Cell

ROW = 20
"""Numbers a frame: t [s], axes (7), sensed aircraft (6), sensed simulator (6)."""
CAPACITY = 36_000
"""Frames the ring holds (10 minutes at 60 Hz); a reader further behind skips ahead."""
CHECK_EVERY = 60
"""Frames between two looks at whether the view's process still runs (a second at 60 Hz)."""
START_TIMEOUT = 60.0
"""Longest [s] the view's process may take to serve its page."""


class _Ring:
    """The shared ring: a header (frames written, stop flag) and ``capacity`` rows."""

    def __init__(self, shm: shared_memory.SharedMemory, capacity: int):
        self.shm, self.capacity = shm, capacity
        self.header = np.ndarray((2,), np.int64, shm.buf)
        self.rows = np.ndarray((capacity, ROW), np.float64, shm.buf, offset=16)

    def take(self, read: int) -> tuple[np.ndarray, int]:
        """The rows written since frame ``read`` (a reader more than the ring behind gets
        the newest ``capacity`` less one; the slot being written next is never read), and
        the frame to read from next time."""
        written = int(self.header[0])
        read = max(read, written - self.capacity + 1)
        slots = np.arange(read, written) % self.capacity
        return self.rows[slots].copy(), written

    def release(self) -> None:
        del self.header, self.rows  # the buffer's views, before it closes
        self.shm.close()


def _serve(cell: Cell, host: str, port: int, title: str, name: str, capacity: int,
           conn, parent: int) -> None:
    """The view's process: serves the page, follows the ring until told to stop or the
    flight's process is gone. Ctrl-C reaches the whole process group: the flight ends the
    view when it has wound down, not the key (SIGTERM still ends it: how multiprocessing
    stops a process left running at exit)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    from pipeline.view.page import ViewPage

    ring = _Ring(shared_memory.SharedMemory(name=name), capacity)
    try:
        try:
            page = ViewPage(cell, host, port, title)
        except ViewError as exc:
            conn.send(("error", str(exc)))
            return
        with page:
            timeline = page.follow(title)
            conn.send(("url", page.url))
            read = 0
            while not ring.header[1] and os.getppid() == parent:
                rows, read = ring.take(read)
                for row in rows:
                    timeline.append(row[0], row[1:8], row[8:14], row[14:20])
                time.sleep(0.05)
    finally:
        ring.release()


class LiveView:
    """The view of a flight, served by a process of its own. :meth:`append` takes a frame
    (a few microseconds: a row written into shared memory)."""

    def __init__(self, cell: Cell, host: str, port: int, title: str,
                 capacity: int = CAPACITY):
        self._capacity = capacity
        shm = shared_memory.SharedMemory(create=True, size=16 + 8 * ROW * capacity)
        self._ring = _Ring(shm, capacity)
        self._ring.header[:] = 0
        context = multiprocessing.get_context("spawn")
        ours, theirs = context.Pipe()
        self._process = context.Process(
            target=_serve, name="robocue-view", daemon=True,
            args=(cell, host, port, title, shm.name, capacity, theirs, os.getpid()))
        try:
            self._process.start()
            theirs.close()
            if not ours.poll(START_TIMEOUT):
                raise ViewError(f"the view's process did not serve within {START_TIMEOUT:.0f} s")
            kind, text = ours.recv()
        except EOFError:
            self._process.join(timeout=5)
            kind, text = "error", f"the view's process ended (exit {self._process.exitcode})"
        except BaseException:
            self.close()
            raise
        finally:
            ours.close()
        if kind == "error":
            self.close()
            raise ViewError(text)
        self.url = text
        self._written = 0
        self.lost: str | None = None
        """Why the view's process is gone, once :meth:`append` has seen it (None while it
        serves)."""
        self.lost_at = 0.0
        """The flight's time [s] when it was seen gone."""

    def append(self, t: float, axes, sensed_aircraft, sensed_simulator) -> None:
        """Writes a frame at ``t`` [s] for the view's process; once a second of frames it
        looks whether that process still runs: one that ended (killed, crashed) is said once
        on stderr and kept in :attr:`lost`, and the flight goes on without the view."""
        if self.lost is not None:
            return
        if self._written % CHECK_EVERY == 0 and not self._process.is_alive():
            self.lost = (f"the 3-D view's process ended (exit {self._process.exitcode}) at "
                         f"t = {t:.1f} s: the flight goes on without the view")
            self.lost_at = t
            print(f"robocue: {self.lost}", file=sys.stderr, flush=True)
            return
        row = self._ring.rows[self._written % self._capacity]
        row[0] = t
        row[1:8], row[8:14], row[14:20] = axes, sensed_aircraft, sensed_simulator
        self._written += 1
        self._ring.header[0] = self._written

    def close(self) -> None:
        """Stops the view's process and frees the ring."""
        if self._ring is None:
            return
        self._ring.header[1] = 1
        if self._process.pid is not None:
            self._process.join(timeout=10)
        if self._process.is_alive():
            self._process.kill()
            self._process.join(timeout=5)
        shm = self._ring.shm
        self._ring.release()
        self._ring = None
        shm.unlink()

    def __enter__(self) -> "LiveView":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
