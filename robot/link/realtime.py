"""Scheduling for the link's processes: real time for the threads that must answer within a
controller cycle, and the CPUs of a run.

On Linux a thread may ask for SCHED_FIFO at a priority (1..99; needs root or
CAP_SYS_NICE): the kernel then runs it before every ordinary thread (Zenoh's, the flight
model's, the garbage collector's victims), which is what keeps a 4 ms cycle on a loaded host.
Where that is not allowed the thread keeps the ordinary policy and says so once.

In lockstep (offline, on simulated time) the bridge and the mock controller take turns, a
hand-over each way every controller cycle, while the flight runs ahead in the launching
process. On separate CPUs every hand-over wakes a sleeping CPU (on a virtual machine a
halted virtual CPU, which costs about as much as the cycle's work); so the two link
processes share one CPU, where a hand-over is a context switch, and the flight's thread
keeps the others (threads the launching process started before, Zenoh's among them, stay
where they were). In real time the same split keeps the link's SCHED_FIFO threads off the
flight's CPU. Measured with ``tools/bench_main_job.py`` and ``tools/bench_run_realtime.py``;
figures in the documentation's benchmarks (docs/benchmarks.md).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager


def request_realtime(priority: int, name: str) -> bool:
    """SCHED_FIFO at ``priority`` for the calling thread (0: leave it alone). True if
    granted."""
    if priority <= 0 or not hasattr(os, "sched_setscheduler"):
        return False
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except (PermissionError, OSError) as exc:
        print(f"{name}: real-time priority {priority} not granted ({exc.strerror}); "
              "running at the ordinary priority", file=sys.stderr)
        return False
    return True


def release_realtime() -> None:
    """Back to the ordinary policy for the calling thread."""
    os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))


def link_split() -> tuple[int, set[int]] | None:
    """(the CPU the link's processes of a run share, the CPUs left to the flight's thread):
    the last CPU this process may run on, and the rest; None with fewer than two."""
    if not hasattr(os, "sched_getaffinity"):
        return None
    allowed = os.sched_getaffinity(0)
    if len(allowed) < 2:
        return None
    link = max(allowed)
    return link, allowed - {link}


def pin(cpus: set[int]) -> set[int] | None:
    """Pins the calling thread (and the threads it starts from now on) to ``cpus``; returns
    the CPUs it could run on before (None where affinity cannot be set)."""
    if not hasattr(os, "sched_setaffinity"):
        return None
    before = os.sched_getaffinity(0)
    os.sched_setaffinity(0, cpus)
    return before


@contextmanager
def pinned(cpus: set[int] | None) -> Iterator[None]:
    """The calling thread on ``cpus`` for the block and back on its CPUs afterwards, however
    the block ends; left as it is for None, or where the system forbids either change."""
    before = None
    if cpus is not None:
        try:
            before = pin(cpus)
        except OSError:
            pass
    try:
        yield
    finally:
        if before is not None:
            try:
                pin(before)
            except OSError:  # the CPU set changed meanwhile: the system's placement
                pass


@contextmanager
def favoured(nice: int) -> Iterator[int]:
    """Every thread of this process at least at ``nice`` for the block (where allowed:
    root or CAP_SYS_NICE), each back at its own value afterwards; yields how many were
    raised. For a process whose real-time thread shares the interpreter's lock with
    ordinary ones (Zenoh's callbacks): preempted by any busy program while holding the
    lock, they would hold the real-time thread up with it."""
    task = "/proc/self/task"
    changed: dict[int, int] = {}
    if hasattr(os, "setpriority") and os.path.isdir(task):
        for name in os.listdir(task):
            try:
                tid = int(name)
                before = os.getpriority(os.PRIO_PROCESS, tid)
                if before > nice:
                    os.setpriority(os.PRIO_PROCESS, tid, nice)
                    changed[tid] = before
            except (OSError, ValueError):  # not allowed; the thread gone meanwhile
                continue
    try:
        yield len(changed)
    finally:
        for tid, before in changed.items():
            try:
                os.setpriority(os.PRIO_PROCESS, tid, before)
            except OSError:  # the thread ended in the block
                pass
