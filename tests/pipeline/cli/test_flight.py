"""The robocue command behaves like a good Unix tool: help everywhere, one-line errors."""

import json
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from aircraft.recording import read_run
from aircraft.scenario import shipped_scenarios
from tests.pipeline.cli.runner import (
    assert_one_line_error,
    datagram_listener,
    robocue,
    robocue_process,
)

SUBCOMMANDS = ("scenarios", "aircraft", "fly", "export")


def test_console_script_is_installed():
    script = shutil.which("robocue", path=str(Path(sys.executable).parent))
    assert script is not None
    proc = subprocess.run([script, "--help"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and "fly" in proc.stdout


@pytest.mark.parametrize("command", SUBCOMMANDS)
def test_every_subcommand_has_help(command):
    proc = robocue(command, "--help")
    assert proc.returncode == 0
    assert proc.stdout.startswith(f"usage: robocue {command}")


def test_scenarios_lists_every_shipped_scenario():
    proc = robocue("scenarios")
    assert proc.returncode == 0
    names = [line.split()[0] for line in proc.stdout.splitlines()]
    assert names == list(shipped_scenarios())
    rows = json.loads(robocue("scenarios", "--json").stdout)
    assert {r["name"] for r in rows} == set(shipped_scenarios())


@pytest.mark.parametrize("argv, code, message", [
    (("fly", "lrop-99x"), 2, "unknown scenario 'lrop-99x'"),
    (("fly", "cruise-1c", "--aircraft", "c999"), 2, "unknown aircraft 'c999'"),
    (("robot", "ik", "9000", "0", "2500", "0", "0", "0"), 1, "pose not reachable"),
    (("evaluate", "--sequential", "--algos", "fancy"), 2, "unknown algorithm 'fancy'"),
])
def test_one_line_errors_in_a_fresh_interpreter(argv, code, message):
    """The other tests run the command in this interpreter; here the whole process's stderr
    (what JSBSim, Pinocchio or Dask might print on their own) is one line too."""
    assert_one_line_error(robocue_process(*argv), code, message)


def test_unknown_scenario():
    assert_one_line_error(robocue("fly", "lrop-99x"), 2, "unknown scenario 'lrop-99x'")


def test_unknown_aircraft():
    assert_one_line_error(robocue("fly", "cruise-1c", "--aircraft", "c999"), 2,
                          "unknown aircraft 'c999'")


def test_bad_arguments_exit_2():
    proc = robocue("fly")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr


def test_malformed_scenario_names_the_line(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('name = "bad"\naircraft = "c172p"\nrunway = LROP\n')
    assert_one_line_error(robocue("fly", str(path)), 2, "bad.toml:3:")


SHORT = """\
name = "{name}"
description = "short test flight"
aircraft = "c172p"
runway = "LROP/08R"
nominal_duration_s = 5

[initial]
start = "airborne"
height_ft = {height}
airspeed_kt = {speed}

[[phase]]
kind = "timed"
duration_s = {duration}
{extra}
"""


def _short(tmp_path, name, height=1000, speed=90, duration=5, extra=""):
    path = tmp_path / f"{name}.toml"
    path.write_text(textwrap.dedent(SHORT.format(name=name, height=height, speed=speed,
                                                 duration=duration, extra=extra)))
    return str(path)


def test_impossible_initial_condition(tmp_path):
    """A start that cannot be trimmed is a one-line error and leaves no empty database."""
    proc = robocue("fly", _short(tmp_path, "slow", speed=8), cwd=tmp_path)
    assert_one_line_error(proc, 2, "cannot be trimmed")
    assert not (tmp_path / "slow.db").exists()


def test_jsbsims_errors_are_one_line_in_a_fresh_interpreter(tmp_path):
    """A trim that fails and a flight that diverges, JSBSim running: nothing of its own on
    the process's stderr."""
    assert_one_line_error(robocue_process("fly", _short(tmp_path, "slow", speed=8),
                                          cwd=tmp_path), 2, "cannot be trimmed")
    path = _short(tmp_path, "dive", height=300, duration=60, extra="elevator = 1.0\nthrottle = 1.0")
    assert_one_line_error(robocue_process("fly", path, "--out", str(tmp_path / "dive.db")), 1,
                          "flight diverged at t=")


def test_diverging_flight_exits_1_and_keeps_the_recording(tmp_path):
    path = _short(tmp_path, "dive", height=300, duration=60, extra="elevator = 1.0\nthrottle = 1.0")
    proc = robocue("fly", path, "--out", str(tmp_path / "dive.db"))
    assert_one_line_error(proc, 1, "flight diverged at t=")
    run, samples = read_run(tmp_path / "dive.db")
    assert run.status == "diverged" and len(samples) == run.frames > 0


def test_fly_then_export(tmp_path):
    """fly records a run (JSON summary on request); export writes the documented CSV."""
    proc = robocue("fly", _short(tmp_path, "hold"), "--out", str(tmp_path / "hold.db"), "--json")
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout)
    assert summary["frames"] == 301 and summary["scenario"] == "hold"
    proc = robocue("export", str(tmp_path / "hold.db"), "--csv", str(tmp_path / "hold.csv"))
    assert proc.returncode == 0, proc.stderr
    lines = (tmp_path / "hold.csv").read_text().splitlines()
    assert lines[0].startswith("t,fx,fy,fz,p,q,r,") and len(lines) == 302


def test_export_of_a_missing_database(tmp_path):
    assert_one_line_error(robocue("export", str(tmp_path / "none.db"), "--csv", "x.csv"), 2,
                          "no such run database")


def test_default_output_is_named_after_the_scenario(tmp_path):
    proc = robocue("fly", _short(tmp_path, "named"), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "named.db").is_file()
    assert "recorded as run 1" in proc.stdout


def _files(directory):
    return sorted(p.name for p in directory.iterdir())


def test_no_command_writes_over_its_own_input(tmp_path):
    """export, fly, tune and run refuse an output that is one of their inputs (also by
    another name), before anything is written."""
    from aircraft.csv_layout import write_csv
    from aircraft.recording import RunRecorder

    scenario = Path(_short(tmp_path, "hold"))
    with RunRecorder(tmp_path / "good.db") as recorder:
        recorder.begin("hold", "mock", 60, 120, False)
        recorder.finish("completed")
    write_csv([], tmp_path / "in.csv")
    (tmp_path / "link.db").symlink_to(tmp_path / "good.db")
    before = {name: (tmp_path / name).read_bytes() for name in _files(tmp_path)}
    for argv in (
        ["export", "good.db", "--csv", "good.db"],
        ["export", "good.db", "--csv", "link.db"],
        ["fly", str(scenario), "--out", str(scenario)],
        ["tune", "in.csv", "--out", "in.csv"],
        ["tune", "in.csv", "--out", "f.toml", "--report", "in.csv"],
        ["run", str(scenario), "--report", str(scenario)],
        ["run", str(scenario), "--out", "x.db", "--report", "x.db"],
    ):
        proc = robocue(*argv, cwd=tmp_path)
        assert_one_line_error(proc, 2, "input of this command" if "x.db" not in argv
                              else "named for two outputs")
    assert {name: (tmp_path / name).read_bytes() for name in _files(tmp_path)} == before


def test_a_database_that_is_not_robocues_is_never_written(tmp_path):
    """fly --out on a file that is not SQLite, or on another program's SQLite database."""
    import sqlite3

    (tmp_path / "notes.db").write_text("not a database\n")
    db = sqlite3.connect(tmp_path / "other.db")
    db.execute("CREATE TABLE contacts (name TEXT)")
    db.commit()
    db.close()
    before = {name: (tmp_path / name).read_bytes() for name in _files(tmp_path)}
    scenario = _short(tmp_path, "hold")
    assert_one_line_error(robocue("fly", scenario, "--out", str(tmp_path / "notes.db")), 2,
                          "not SQLite")
    assert_one_line_error(robocue("fly", scenario, "--out", str(tmp_path / "other.db")), 2,
                          "a SQLite database of another program")
    assert_one_line_error(robocue("fly", scenario, "--out", "/dev/null"), 2, "not a regular file")
    assert {name: (tmp_path / name).read_bytes() for name in before} == before
    assert _files(tmp_path) == ["hold.toml", "notes.db", "other.db"]


def test_run_refuses_an_unwritable_report_before_it_starts(tmp_path):
    proc = robocue("run", "cruise-1c", "--out", str(tmp_path / "r.db"), "--report",
                   "/proc/robocue/r.html")
    assert_one_line_error(proc, 2, "cannot write")
    assert _files(tmp_path) == []


@pytest.mark.parametrize("option, content", [
    ("scenario", SHORT.format(name="caf\u00e9", height=1000, speed=90, duration=5, extra="")),
    ("--cueing", "[tilt]\n# r\u00e9glage\n"),
    ("--cell", "# cellule \u00e0 Bucarest\n"),
])
def test_toml_that_is_not_utf8_is_a_one_line_error(tmp_path, option, content):
    path = tmp_path / "latin1.toml"
    path.write_bytes(content.encode("latin-1"))
    argv = {"scenario": ["fly", str(path)],
            "--cueing": ["cue", "x.csv", "--cueing", str(path)],
            "--cell": ["robot", "fk", "0", "0", "0", "0", "0", "0", "--cell", str(path)]}[option]
    if option == "--cueing":
        from aircraft.csv_layout import write_csv

        write_csv([], tmp_path / "x.csv")
    assert_one_line_error(robocue(*argv, cwd=tmp_path), 2, "latin1.toml:")
    assert "not UTF-8 text" in robocue(*argv, cwd=tmp_path).stderr


def test_scenario_names_are_plain_and_the_default_database_stays_here(tmp_path):
    """A scenario's name with a path or a NUL in it is refused; a shipped name with a path is
    unknown; the default database of a scenario file is named after the file."""
    (tmp_path / "deep").mkdir()
    for name in ("../../escaped", "nul\\u0000name"):
        path = tmp_path / "deep" / "odd.toml"
        path.write_text(textwrap.dedent(SHORT.format(name=name, height=1000, speed=90,
                                                     duration=5, extra="")))
        assert_one_line_error(robocue("fly", str(path), cwd=tmp_path / "deep"), 2,
                              "is not a plain name")
    assert_one_line_error(robocue("fly", "../cruise-1c", cwd=tmp_path), 2,
                          "unknown scenario '../cruise-1c'")
    assert _files(tmp_path) == ["deep"] and _files(tmp_path / "deep") == ["odd.toml"]


def test_an_empty_aircraft_name_is_an_error(tmp_path):
    assert_one_line_error(robocue("fly", "cruise-1c", "--aircraft", "", cwd=tmp_path), 2,
                          "unknown aircraft ''")
    assert _files(tmp_path) == []


@pytest.mark.jsbsim
def test_fly_realtime_slaves_flightgear(tmp_path):
    """``fly --realtime --flightgear``: a datagram a frame, each of FlightGear's version and
    size, carrying the recorded samples' positions."""
    import struct

    with datagram_listener() as (port, waiting):
        proc = robocue("fly", "takeoff-rotation", "--realtime", "--duration", "0.5", "--json",
                       "--out", tmp_path / "fg.db", "--flightgear", f"127.0.0.1:{port}")
        datagrams = waiting()
    assert proc.returncode == 0, proc.stderr
    _, samples = read_run(tmp_path / "fg.db")
    assert json.loads(proc.stdout)["flightgear_datagrams"] == len(samples) == len(datagrams)
    for s, data in zip(samples, datagrams, strict=True):
        version, _, lon, lat, alt = struct.unpack_from(">II3d", data)
        assert (len(data), version) == (408, 24) and (lon, lat, alt) == (s.lon, s.lat, s.alt_msl)


@pytest.mark.parametrize("argv, message", [
    (["--flightgear", "127.0.0.1:5550"], "--flightgear needs --realtime"),
    (["--realtime", "--flightgear", "5550"], "expected HOST:PORT"),
    (["--realtime", "--flightgear", "no-such-host.invalid:5550"], "no-such-host.invalid"),
])
def test_flightgear_address_errors(tmp_path, argv, message):
    proc = robocue("fly", "takeoff-rotation", "--out", tmp_path / "x.db", *argv)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and message in lines[0], proc.stderr
    assert not (tmp_path / "x.db").exists()
