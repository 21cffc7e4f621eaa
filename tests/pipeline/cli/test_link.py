"""The link's commands serve until a signal, and exit 1 when their serving thread ended on
its own instead."""

import threading

import pytest

from robot.link.messages import BridgeStatus
from robot.link.serving import serve_until_stopped as _serve_until_stopped
from tests.pipeline.cli.runner import robocue


class _Service:
    def __init__(self, lives: int):
        self.lives = lives
        self.closed = False
        self.wound_down = False

    @property
    def serving(self) -> bool:
        self.lives -= 1
        return self.lives > 0

    def status(self):
        return BridgeStatus(state="holding")

    def wind_down(self, timeout: float = 5.0) -> bool:  # LinkService's signature
        self.wound_down = True
        return True

    def close(self) -> None:
        self.closed = True


def test_a_service_whose_thread_ended_exits_1_with_one_line(capsys):
    service = _Service(lives=3)
    assert _serve_until_stopped(service, threading.Event()) == 1
    assert not service.wound_down  # nothing to wind down: its thread had ended
    out, err = capsys.readouterr()
    assert service.closed and '"state": "holding"' in out
    assert err.count("\n") == 1 and "serving thread ended" in err


def test_a_signal_stops_a_serving_service_with_exit_0(capsys):
    stop = threading.Event()
    stop.set()
    service = _Service(lives=1000)
    assert _serve_until_stopped(service, stop) == 0
    assert service.closed and capsys.readouterr().err == ""
    assert service.wound_down  # before it was closed: the bridge brings the robot to rest


@pytest.mark.parametrize("value, message", [("4096", "this machine's CPUs are 0 to"),
                                            ("-1", "this machine's CPUs are 0 to"),
                                            ("2147483648", "this machine's CPUs are 0 to"),
                                            ("one", "not a CPU number: 'one'")])
def test_a_cpu_that_is_not_one_of_the_machines_is_a_usage_error(value, message):
    for command in ("bridge", "mock-robot"):
        proc = robocue(command, "--cpu", value)
        lines = proc.stderr.strip().splitlines()
        assert proc.returncode == 2 and len(lines) == 1, proc.stderr
        assert lines[0].startswith(f"robocue {command}: error: argument --cpu: ")
        assert message in lines[0]
