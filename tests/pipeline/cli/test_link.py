"""The link's commands serve until a signal, and exit 1 when their serving thread ended on
its own instead."""

import threading

from pipeline.cli.link import _serve_until_stopped
from robot.link.messages import BridgeStatus
from tests.pipeline.cli.runner import assert_one_line_error, robocue


class _Service:
    def __init__(self, lives: int):
        self.lives = lives
        self.closed = False

    @property
    def serving(self) -> bool:
        self.lives -= 1
        return self.lives > 0

    def status(self):
        return BridgeStatus(state="holding")

    def close(self) -> None:
        self.closed = True


def test_a_service_whose_thread_ended_exits_1_with_one_line(capsys):
    service = _Service(lives=3)
    assert _serve_until_stopped(service, threading.Event()) == 1
    out, err = capsys.readouterr()
    assert service.closed and '"state": "holding"' in out
    assert err.count("\n") == 1 and "serving thread ended" in err


def test_a_signal_stops_a_serving_service_with_exit_0(capsys):
    stop = threading.Event()
    stop.set()
    service = _Service(lives=1000)
    assert _serve_until_stopped(service, stop) == 0
    assert service.closed and capsys.readouterr().err == ""


def test_a_cpu_the_process_cannot_run_on_is_a_one_line_error():
    for command in ("bridge", "mock-robot"):
        assert_one_line_error(robocue(command, "--cpu", "4096"), 2, "--cpu 4096: cannot run")
