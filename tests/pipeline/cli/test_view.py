"""``robocue view`` as a command: it serves a recorded run and says where; runs without
motion, missing files, bad ports and addresses are one-line errors."""

import threading
import urllib.request

import pytest

from aircraft.flight import fly
from aircraft.mock_model import MockFlightModel, MotionScript
from aircraft.recording import RunRecorder
from aircraft.scenario import load_scenario
from robot.link.ports import free_port
from tests.pipeline.cli.runner import assert_one_line_error, robocue
from tests.pipeline.view.recorded import record


@pytest.mark.jsbsim
def test_view_serves_the_run_and_says_where(tmp_path):
    record(tmp_path / "run.db", seconds=2.0)
    port = free_port()
    fetched = []

    def fetch():
        for _ in range(100):
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}", timeout=2) as reply:
                    fetched.append(reply.read())
                return
            except OSError:
                threading.Event().wait(0.1)

    getter = threading.Thread(target=fetch)
    getter.start()
    proc = robocue("view", tmp_path / "run.db", "--no-browser", "--port", port, "--seconds", "3")
    getter.join()
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[0] == f"view: http://127.0.0.1:{port}"
    assert "run 1: takeoff-rotation (completed, 2.0 s)" in lines[1]
    assert "closest approach" in lines[1]
    assert fetched and b"<html" in fetched[0].lower()


def test_a_flight_without_motion_is_a_one_line_error(tmp_path):
    with RunRecorder(tmp_path / "fly.db") as runs:
        fly(load_scenario("takeoff-rotation"), lambda n: MockFlightModel(MotionScript.level()),
            recorder=runs, until=1.0)
    assert_one_line_error(robocue("view", tmp_path / "fly.db", "--no-browser"), 2,
                          "holds no robot motion")
    assert_one_line_error(robocue("view", tmp_path / "none.db", "--no-browser"), 2,
                          "no such run database")


@pytest.mark.parametrize("argv, message", [(["--port", "0"], "a port is 1 to 65535"),
                                           (["--port", "x"], "not a port number")])
def test_bad_ports_are_usage_errors(tmp_path, argv, message):
    proc = robocue("view", tmp_path / "run.db", *argv)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and message in lines[0], proc.stderr


@pytest.mark.jsbsim
def test_an_address_this_machine_cannot_serve_is_a_one_line_error(tmp_path):
    record(tmp_path / "run.db", seconds=1.0)
    assert_one_line_error(robocue("view", tmp_path / "run.db", "--no-browser", "--host",
                                  "no-such-host.invalid"), 2, "cannot serve the view")
