"""Real-time scheduling for the threads that must answer within a controller cycle.

On Linux a thread may ask for SCHED_FIFO at a priority (1..99; needs root or
CAP_SYS_NICE): the kernel then runs it before every ordinary thread (Zenoh's, the flight
model's, the garbage collector's victims), which is what keeps a 4 ms cycle on a loaded host.
Where that is not allowed the thread keeps the ordinary policy and says so once.
"""

from __future__ import annotations

import os
import sys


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
