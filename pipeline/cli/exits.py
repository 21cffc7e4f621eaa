"""The exit statuses of ``robocue`` and the one map from what went wrong to them.

0 success; 1 a run that started but ended in an error (divergence, timeout, an unreachable
pose, a process of the link that did not start or ended); 2 a user mistake (unknown name,
malformed file, bad arguments); 130 interrupted (SIGINT), 143 terminated (SIGTERM): both
stop cleanly, a run recorded as 'interrupted'.
"""

from __future__ import annotations

import signal

from aircraft.errors import AircraftError, FlightDiverged, RecordingError
from aircraft.flight import ScenarioTimeout
from pipeline.errors import PipelineError, RunError
from robot.errors import LinkProcessError, RobotError, UnreachablePose

EXIT_OK = 0
EXIT_RUN_FAILED = 1
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130
EXIT_TERMINATED = 128 + signal.SIGTERM


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised wherever the main thread is, as Ctrl-C raises KeyboardInterrupt: every
    clean stop written for an interrupt (a run recorded as 'interrupted', its processes
    stopped, temporary and scratch directories removed) serves a termination too."""


def exit_status(exc: BaseException) -> tuple[int, str] | None:
    """The exit status and the one line for ``exc`` (None: not one of robocue's, let it
    propagate). The first match in this order wins (a RunError is also a PipelineError)."""
    if isinstance(exc, (FlightDiverged, ScenarioTimeout)):
        return EXIT_RUN_FAILED, f"robocue: error: {exc} (the recording up to that point is kept)"
    if isinstance(exc, (RunError, UnreachablePose, LinkProcessError)):
        return EXIT_RUN_FAILED, f"robocue: error: {exc}"
    if isinstance(exc, (AircraftError, RecordingError, PipelineError, RobotError)):
        return EXIT_USAGE, f"robocue: error: {exc}"
    if isinstance(exc, Terminated):
        return EXIT_TERMINATED, "robocue: terminated"
    if isinstance(exc, KeyboardInterrupt):
        return EXIT_INTERRUPTED, "robocue: interrupted"
    return None
