"""robocue run: a scenario through the whole chain to the mock controller, its recording,
summary and report, and what happens when a process of the chain dies."""

import shutil
import sqlite3
import subprocess
import threading

import pytest

from pipeline.cli import main
from pipeline.cueing_config import load_config
from pipeline.errors import RunError
from pipeline.run import run
from robot.cell import load_cell

pytestmark = [pytest.mark.jsbsim, pytest.mark.hil]


def _tables(path):
    db = sqlite3.connect(str(path))
    try:
        return {t: db.execute(f"SELECT COUNT(*) FROM {t}").fetchone()[0]
                for t in ("samples", "cues", "joint_commands", "controller_feedback",
                          "stage_costs")}, db.execute("SELECT status FROM runs").fetchall()
    finally:
        db.close()


def test_a_scenario_through_the_whole_chain(tmp_path, capsys):
    out = tmp_path / "takeoff.db"
    assert main(["run", "takeoff-rotation", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "0 faults" in printed and "limit violations 0" in printed
    counts, status = _tables(out)
    assert status == [("completed",)]
    assert counts["samples"] == counts["cues"] == counts["stage_costs"] > 2000
    assert abs(counts["joint_commands"] * 0.004 - counts["samples"] / 60) < 0.01
    assert counts["controller_feedback"] >= counts["joint_commands"]  # it played them all
    report = out.with_suffix(".html")
    assert report.is_file()
    chromium = shutil.which("chromium")
    assert chromium, "the report test needs Debian's chromium (.ci/run installs it)"
    profile = tmp_path / "chromium"
    dom = subprocess.run(
        [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
         "--no-first-run", "--disable-background-networking", "--disable-component-update",
         "--disable-sync", f"--user-data-dir={profile}", "--virtual-time-budget=5000",
         "--dump-dom", report.as_uri()], capture_output=True, text=True, timeout=120).stdout
    assert 'data-figures="4"' in dom and 'data-figures-loaded="4"' in dom


@pytest.mark.parametrize("victim, name", [("controller", "mock-robot"), ("bridge", "bridge")])
def test_a_process_killed_mid_run_stops_it_cleanly(tmp_path, victim, name):
    out = tmp_path / "killed.db"

    def kill_later(link):
        threading.Timer(3.0, getattr(link, victim).kill).start()

    with pytest.raises(RunError, match=f"{name} process ended") as info:
        run("lrop-08r-circuit", load_config(), load_cell(), out, on_started=kill_later)
    assert "recording up to that point is kept" in str(info.value)
    counts, status = _tables(out)
    assert status == [("failed",)]
    assert 0 < counts["samples"] < 26443 and counts["cues"] <= counts["samples"]
    assert counts["cues"] >= counts["samples"] - 60  # batches of a second at most
