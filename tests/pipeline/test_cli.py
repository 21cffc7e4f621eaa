"""The robocue command behaves like a good Unix tool: help everywhere, one-line errors."""

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from aircraft.recording import read_run
from aircraft.scenario import shipped_scenarios

SUBCOMMANDS = ("scenarios", "aircraft", "fly", "export")


def robocue(*args, cwd=None):
    """Runs the CLI in a fresh interpreter: real exit codes, real stderr."""
    return subprocess.run([sys.executable, "-m", "pipeline.cli", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=300,
                          env={**os.environ, "PYTHONPATH": str(Path(__file__).parents[2])})


def assert_one_line_error(proc, code, pattern):
    assert proc.returncode == code, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    assert lines[0].startswith("robocue: error: ")
    assert pattern in lines[0]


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
    assert_one_line_error(robocue("fly", str(path)), 2, "line 3")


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
