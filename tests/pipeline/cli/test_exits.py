"""One map from what went wrong to the exit status and its one line."""

import pytest

from aircraft.errors import FlightDiverged
from pipeline.cli.exits import (
    EXIT_INTERRUPTED,
    EXIT_RUN_FAILED,
    EXIT_TERMINATED,
    EXIT_USAGE,
    Terminated,
    exit_status,
)
from pipeline.errors import ControlsError, RunError
from robot.errors import LinkConfigError, LinkProcessError, LinkTimeout, UnreachablePose


@pytest.mark.parametrize("exc, status", [
    (RunError("x"), EXIT_RUN_FAILED),
    (LinkProcessError("x"), EXIT_RUN_FAILED),
    (LinkTimeout("x"), EXIT_RUN_FAILED),
    (LinkConfigError("x"), EXIT_USAGE),
    (ControlsError("x"), EXIT_USAGE),
])
def test_each_of_robocues_errors_has_its_status_and_one_line(exc, status):
    assert exit_status(exc) == (status, "robocue: error: x")


def test_an_unreachable_pose_carries_its_residuals():
    exc = UnreachablePose(12.25, 1.5)
    assert (exc.position_error_mm, exc.rotation_error_deg) == (12.25, 1.5)
    assert exit_status(exc) == (EXIT_RUN_FAILED, "robocue: error: pose not reachable: closest "
                                                 "is 12.2 mm and 1.50 deg away")


def test_a_flight_that_diverged_keeps_its_recording_and_stops_are_clean():
    status, line = exit_status(FlightDiverged(1.0, "p", 1e9, "beyond the guard"))
    assert status == EXIT_RUN_FAILED and line.endswith("(the recording up to that point is kept)")
    assert exit_status(Terminated()) == (EXIT_TERMINATED, "robocue: terminated")
    assert exit_status(KeyboardInterrupt()) == (EXIT_INTERRUPTED, "robocue: interrupted")


def test_anything_else_is_not_robocues_to_explain():
    assert exit_status(ValueError("a bug")) is None and exit_status(RuntimeError()) is None
