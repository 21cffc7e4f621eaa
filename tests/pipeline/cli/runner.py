"""Running the robocue command line from the tests: in this interpreter (the default: the
imports are paid once for the suite) or in a fresh one (real process boundaries: what a
library prints on its own file descriptors, signals, the console script)."""

from __future__ import annotations

import contextlib
import io
import os
import socket
import subprocess
import sys
import traceback
from pathlib import Path

ROOT = Path(__file__).parents[3]


def robocue(*args, cwd=None) -> subprocess.CompletedProcess:
    """``robocue ARGS`` through :func:`pipeline.cli.main.main` in this interpreter, with its
    stdout, stderr and exit status as a finished process would have them (an exception the
    command does not handle: a traceback and exit 1, as Python's own)."""
    from pipeline.cli.main import main

    out, err = io.StringIO(), io.StringIO()
    previous = Path.cwd()
    argv = [str(a) for a in args]
    try:
        if cwd is not None:
            os.chdir(cwd)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                status = main(argv)
            except SystemExit as exc:  # argparse's usage errors and --help
                status = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
                if exc.code is not None and not isinstance(exc.code, int):
                    print(exc.code, file=sys.stderr)
            except BaseException:  # noqa: B036 - what Python would print and exit with
                traceback.print_exc()
                status = 1
    finally:
        os.chdir(previous)
    return subprocess.CompletedProcess(["robocue", *argv], status or 0, out.getvalue(),
                                       err.getvalue())


def robocue_process(*args, cwd=None) -> subprocess.CompletedProcess:
    """``robocue ARGS`` in a fresh interpreter: real exit codes, real stderr."""
    return subprocess.run([sys.executable, "-m", "pipeline.cli", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd, timeout=300,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})


def assert_one_line_error(proc, code, pattern):
    assert proc.returncode == code, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    assert lines[0].startswith("robocue: error: ")
    assert pattern in lines[0]


@contextlib.contextmanager
def datagram_listener():
    """A UDP socket on a free loopback port with a large buffer, and a function that
    returns every datagram waiting on it: ``with datagram_listener() as (port, waiting)``."""
    receiver = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        receiver.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
        receiver.bind(("127.0.0.1", 0))
        receiver.settimeout(0.0)

        def waiting() -> list[bytes]:
            datagrams = []
            while True:
                try:
                    datagrams.append(receiver.recv(2048))
                except BlockingIOError:
                    return datagrams

        yield receiver.getsockname()[1], waiting
    finally:
        receiver.close()
