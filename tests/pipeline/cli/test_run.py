"""``robocue live`` as a command: recorded with --out, slaving FlightGear; bad outputs refused
before anything flies."""

import json
import socket
import struct

import pytest

from aircraft.recording import read_run
from robot.link.ports import free_port
from tests.pipeline.cli.runner import (
    assert_one_line_error,
    datagram_listener,
    robocue,
    robocue_process,
)


@pytest.mark.jsbsim
@pytest.mark.hil
def test_live_records_slaves_flightgear_and_serves_the_view(tmp_path):
    """Two seconds live without a pilot: 121 frames recorded, a FlightGear datagram each,
    at the recorded positions; the view served where it says, and gone afterwards."""
    port = free_port()
    with datagram_listener() as (flightgear, waiting):
        proc = robocue("live", "--seconds", "2", "--out", tmp_path / "live.db",
                       "--flightgear", f"127.0.0.1:{flightgear}",
                       "--view", "--no-browser", "--port", port)
        datagrams = waiting()
    assert proc.returncode == 0, proc.stderr
    assert f"view: http://127.0.0.1:{port}" in proc.stdout.splitlines()
    with pytest.raises(OSError):  # the view's process ended with the flight
        socket.create_connection(("127.0.0.1", port), timeout=2).close()
    result = json.loads(proc.stdout.splitlines()[-1])
    assert result["frames"] == 121 and result["database"] == str(tmp_path / "live.db")
    info, samples = read_run(tmp_path / "live.db")
    assert info.id == result["run_id"] and info.status == "completed" and len(samples) == 121
    assert len(datagrams) == 121
    for s, data in zip(samples, datagrams, strict=True):
        lon, lat, alt = struct.unpack_from(">3d", data, 8)
        assert (lon, lat, alt) == (s.lon, s.lat, s.alt_msl)


def test_live_refuses_an_output_that_is_not_a_run_database(tmp_path):
    other = tmp_path / "notes.db"
    other.write_text("not a database")
    assert_one_line_error(robocue("live", "--seconds", "1", "--out", other), 2,
                          "not a run database")
    assert other.read_text() == "not a database"


def test_live_refuses_an_unknown_runway_before_writing_anything(tmp_path):
    proc = robocue("live", "--runway", "99X", "--out", tmp_path / "live.db", "--view",
                   "--no-browser", "--port", free_port())
    assert_one_line_error(proc, 2, "unknown runway 'LROP/99X'")
    assert not (tmp_path / "live.db").exists() and "view:" not in proc.stdout


@pytest.mark.jsbsim
@pytest.mark.hil
def test_live_view_from_a_fresh_interpreter(tmp_path):
    """``python -m pipeline.cli live --view`` in a fresh interpreter: the view's process
    spawned, served, and the flight through."""
    port = free_port()
    proc = robocue_process("live", "--seconds", "1", "--view", "--no-browser", "--port", port)
    assert proc.returncode == 0, proc.stderr
    assert f"view: http://127.0.0.1:{port}" in proc.stdout.splitlines()
    assert json.loads(proc.stdout.splitlines()[-1])["frames"] == 61


@pytest.mark.parametrize("faults, diverged, reason", [
    (0, False, ""),
    (2, False, "the controller faulted 2 time(s) (bridge holding)"),
    (0, True, "the flight model diverged and the flight ended held, never reset"),
    (-1, False, "no status ever came from the controller"),
])
def test_a_failed_live_flight_says_why(faults, diverged, reason):
    """A live flight whose controller faulted, or that ended held after a divergence, fails
    (exit 1) and says why on one line; a clean one does not."""
    from pipeline.cli.run import live_failure
    from pipeline.live.flight import LiveOutcome

    outcome = LiveOutcome(600, 0, 0.0, 500, 0, 0, 0, faults, "holding", int(diverged), diverged)
    assert live_failure(outcome) == reason
