"""Child processes that end with their parent, however the parent ends.

The parent holds the write end of a pipe and hands the read end to each child; nothing is
ever written. When the parent process ends, whether it returns, raises or is killed with
SIGKILL, the kernel closes its descriptors and the child's read returns end-of-file: the
child then stops itself with SIGTERM (its ordinary clean stop, which frees its ports), and
with SIGKILL if that has not ended it within :data:`GRACE`.

A pipe rather than ``prctl(PR_SET_PDEATHSIG)``: that signal follows the parent *thread* that
forked the child (children started from a worker thread would be stopped when the thread
ends), it is set in a ``preexec_fn``, which is unsafe in a process that already runs Zenoh's
threads, and a parent that dies between the fork and the prctl goes unnoticed. The pipe
exists before the fork, so even a parent that dies at once is seen, and it works beyond Linux.

``python -m robot.link.lifeline FD MODULE ARGS...`` runs ``python -m MODULE ARGS...`` tied to the
read end FD.
"""

from __future__ import annotations

import os
import runpy
import signal
import sys
import threading
import time

GRACE = 10.0
"""How long [s] a child whose parent ended has to stop on SIGTERM before SIGKILL."""


class Lifeline:
    """The parent's side: :meth:`command` and :attr:`pass_fds` for each child's ``Popen``;
    :meth:`close` (or the parent's end) stops every child still tied to it."""

    def __init__(self):
        # Both ends are non-inheritable: a child gets the read end through pass_fds only,
        # and no child ever holds the write end (it would keep its siblings alive).
        self._read, self._write = os.pipe()

    @property
    def pass_fds(self) -> tuple[int, ...]:
        return (self._read,)

    def command(self, module: str, args: list[str]) -> list[str]:
        """The command line that runs ``python -m module args...`` tied to this lifeline."""
        return [sys.executable, "-m", "robot.link.lifeline", str(self._read), module, *args]

    def close(self) -> None:
        for fd in (self._read, self._write):
            if fd >= 0:
                os.close(fd)
        self._read = self._write = -1


def _stop_when_closed(fd: int) -> None:
    try:
        while os.read(fd, 1):
            pass
    except OSError:
        pass
    os.kill(os.getpid(), signal.SIGTERM)
    time.sleep(GRACE)
    os.kill(os.getpid(), signal.SIGKILL)


def watch(fd: int) -> None:
    """Stops this process once every write end of the pipe ``fd`` reads from has closed."""
    threading.Thread(target=_stop_when_closed, args=(fd,), name="lifeline", daemon=True).start()


def main(argv: list[str]) -> None:
    fd, module, *args = argv
    watch(int(fd))
    sys.argv = [module, *args]
    runpy.run_module(module, run_name="__main__", alter_sys=True)


if __name__ == "__main__":
    main(sys.argv[1:])
