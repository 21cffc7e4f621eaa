"""robocue run: a scenario through the whole chain to the mock controller, its recording,
summary and report, and what happens when a process of the chain dies."""

import dataclasses
import functools
import math
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from aircraft.recording import list_runs, read_events
from pipeline.chain.feedback import ControllerFeedback
from pipeline.cli.main import main
from pipeline.cueing.config import load_config
from pipeline.errors import RunError
from pipeline.run.scenario_run import run
from robot.cell import DEFAULT_CELL, load_cell
from robot.link.messages import JointState, decode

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
    # The whole frame holds every stage and more (autopilot, guard, recording): its p99 is at
    # least each stage's.
    costs = dict(item.rsplit(" ", 2)[:2] for item in
                 printed.split("cost per frame p99")[1].splitlines()[0].strip().split(", "))
    costs = {name: float(value) for name, value in costs.items()}
    assert list(costs) == ["flight", "cueing", "robot", "publish", "whole frame"]
    assert costs["whole frame"] >= max(costs["flight"], costs["cueing"], costs["robot"],
                                       costs["publish"])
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


SHORT_FINAL = """\
name = "short-final"
description = "three seconds of a final"
aircraft = "c172p"
runway = "LROP/08R"
nominal_duration_s = 3
max_duration_s = 10

[initial]
start = "airborne"
x_m = -800
height_ft = 230
airspeed_kt = 68

[[phase]]
kind = "timed"
duration_s = 3
"""


def test_a_neutral_pose_in_collision_is_refused_on_one_line(tmp_path, capsys):
    """The cell file's neutral pose puts the cabin into the track: exit 2 before anything
    starts, the pair named."""
    old = "joints_deg = [0.0, 10.0, -10.0, 0.0, 45.0, 0.0]"
    cell = tmp_path / "cell.toml"
    cell.write_text(DEFAULT_CELL.read_text().replace(old, old.replace("10.0,", "40.0,", 1)))
    assert main(["run", "landing-2a", "--cell", str(cell), "--out", str(tmp_path / "x.db")]) == 2
    error = capsys.readouterr().err.strip()
    assert error.count("\n") == 0 and "track and cabin intersect" in error
    assert not (tmp_path / "x.db").exists()


def test_a_run_inside_the_collision_margin_exits_1(tmp_path, monkeypatch, capsys):
    """A cell built in code past the loader's check, its neutral pose in the track: the
    filter can only hold the robot there, and the delivered motion fails the run: exit 1
    with the reason on one line, the run recorded failed with it."""
    shipped = load_cell()
    neutral = shipped.neutral.copy()
    neutral[2] = math.radians(40.0)
    cell = dataclasses.replace(shipped, neutral=neutral)
    monkeypatch.setattr("pipeline.cli.run.load_checked_cell", lambda path=None: cell)
    scenario = tmp_path / "short-final.toml"
    scenario.write_text(SHORT_FINAL)
    out = tmp_path / "short.db"
    assert main(["run", str(scenario), "--out", str(out)]) == 1
    captured = capsys.readouterr()
    printed = captured.out
    assert "limit violations 0" in printed and "0 faults" in printed
    inside = int(printed.split("setpoints inside the margin ")[1].split()[0])
    assert inside > 0
    error = captured.err.strip()
    assert error.count("\n") == 0 and error.startswith("robocue: error: run 1 failed: ")
    assert f"{inside} setpoints inside the collision margin" in error
    (info,) = list_runs(out)
    assert info.status == "failed"
    assert f"{inside} setpoints inside the collision margin" in info.message
    assert info.message in error


def _pause(pid: int, seconds: float) -> threading.Timer:
    """Stops the process ``pid`` (SIGSTOP) and lets it go on after ``seconds``; the timer
    that does (join it: the process then ends with its harness)."""
    def go_on():
        try:
            os.kill(pid, signal.SIGCONT)
        except ProcessLookupError:
            pass

    os.kill(pid, signal.SIGSTOP)
    timer = threading.Timer(seconds, go_on)
    timer.start()
    return timer


@pytest.mark.parametrize("realtime", [False, True], ids=["offline", "realtime"])
def test_egm_lost_beyond_the_controllers_timeout_ends_and_fails_the_run(tmp_path, monkeypatch,
                                                                        capsys, realtime):
    """The bridge stopped for 1.5 s as the flight starts, beyond the controller's 1 s
    communication timeout: the controller stops EGM, and nothing sent after that is played.
    The run ends there (in real time before the flight's end), the controller's stop an
    event; exit 1 with the cause on one line, the run recorded failed with it."""
    timers = []
    monkeypatch.setattr("pipeline.run.scenario_run.run", functools.partial(
        run, on_started=lambda link: timers.append(_pause(link.bridge.popen.pid, 1.5))))
    scenario = tmp_path / "final.toml"
    scenario.write_text(SHORT_FINAL.replace("duration_s = 3", "duration_s = 6"))
    out = tmp_path / "lost.db"
    try:
        status = main(["run", str(scenario), "--out", str(out), *(["--realtime"] * realtime)])
    finally:
        for timer in timers:
            timer.join()
    captured = capsys.readouterr()
    cause = "communication timeout: EGM stopped"
    assert status == 1
    error = captured.err.strip()
    assert error.count("\n") == 0 and error.startswith("robocue: error: run 1 failed: ")
    assert cause in error
    (info,) = list_runs(out)
    assert info.status == "failed" and cause in info.message
    events = read_events(out, info.id)
    assert [kind for _, kind, message in events if cause in message] == ["controller"]
    assert f"the controller stopped playing the commands: {cause}" in captured.out
    if realtime:
        assert info.frames < 6 * 60 + 1  # the flight ended when the controller stopped


class _FrozenFeedback(ControllerFeedback):
    """The controller's feedback as it would be of a robot that stopped at controller time
    ``FROZEN_AT`` [s] and stood there: every state after it reports the last position
    before it (what the bridge relayed when its clearance guard held the robot)."""

    FROZEN_AT = 1.0

    def __init__(self, motion):
        super().__init__(motion)
        self._held = None

    def take(self, data: bytes) -> None:
        state = decode(JointState, data)
        if state.controller_time < self.FROZEN_AT:
            self._held = list(state.positions)
        elif self._held is not None:
            del state.positions[:]
            state.positions.extend(self._held)
        super().take(state.SerializeToString())


def test_a_robot_that_stops_following_fails_the_run_and_is_named(tmp_path, monkeypatch, capsys):
    """Three seconds of a final whose controller reports the robot standing still from 1 s
    while its setpoints move on: what the summary and the report call delivered is the
    feedback's (the head falls behind), the setpoints' figure beside it; the lapse is an
    event, named in the summary and the report, and fails the run (one line, recorded)."""
    monkeypatch.setattr("pipeline.run.scenario_run.ControllerFeedback", _FrozenFeedback)
    scenario = tmp_path / "short-final.toml"
    scenario.write_text(SHORT_FINAL)
    out = tmp_path / "frozen.db"
    assert main(["run", str(scenario), "--out", str(out)]) == 1
    captured = capsys.readouterr()
    error = captured.err.strip()
    assert error.count("\n") == 0 and error.startswith("robocue: error: run 1 failed: ")
    named = "the robot stopped following its commands for longer than the 50 ms lead 1 time(s)"
    assert named in error and named in captured.out
    (info,) = list_runs(out)
    assert info.status == "failed" and named in info.message
    ((t, message),) = [(t, m) for t, kind, m in read_events(out, info.id) if kind == "following"]
    assert 1.0 < t < 1.2 and "(to the end of the run)" in message
    report = out.with_suffix(".html").read_text()
    assert named in report and message in report
    delivered, setpoints = (
        float(line.split("head by ")[1].split(" mm")[0]) for line in captured.out.splitlines()
        if line.startswith(("  delivered vs cue ", "  setpoints vs cue ")))
    assert delivered > 10 * setpoints


def _count(database: Path, table: str) -> int:
    """Rows of ``table`` committed so far (0 while the database is being created)."""
    try:
        db = sqlite3.connect(f"file:{database}?mode=ro", uri=True, timeout=5)
    except sqlite3.OperationalError:
        return 0
    try:
        return db.execute(f"SELECT COUNT(*) FROM {table}").fetchone()[0]
    except sqlite3.OperationalError:
        return 0
    finally:
        db.close()


def _processes_under(directory: Path) -> list[int]:
    """Pids of the processes whose command line names a file under ``directory`` (the
    bridge's and the mock controller's configuration lives in the run's temp dir)."""
    pids = []
    for entry in os.listdir("/proc"):
        try:
            if entry.isdigit() and str(directory).encode() in Path(f"/proc/{entry}/cmdline").read_bytes():
                pids.append(int(entry))
        except OSError:
            pass
    return pids


class _RunProcess:
    """``robocue run landing-2a`` in a fresh interpreter, its temp files under ``tmp``."""

    def __init__(self, tmp_path: Path):
        self.temp = tmp_path / "tmp"
        self.temp.mkdir()
        self.database = tmp_path / "run.db"
        env = {**os.environ, "TMPDIR": str(self.temp),
               "PYTHONPATH": str(Path(__file__).parents[3])}
        self.popen = subprocess.Popen(
            [sys.executable, "-m", "pipeline.cli", "run", "landing-2a", "--out", str(self.database)],
            cwd=tmp_path, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)

    def wait_until(self, predicate, what: str, timeout: float = 120.0) -> None:
        end = time.monotonic() + timeout
        while not predicate():
            assert self.popen.poll() is None, f"the run ended before {what}: {self.popen.stderr.read()}"
            assert time.monotonic() < end, f"timed out waiting for {what}"
            time.sleep(0.05)

    def close(self) -> None:
        if self.popen.poll() is None:
            self.popen.kill()
        self.popen.wait(timeout=30)
        self.popen.stderr.close()
        for pid in _processes_under(self.temp):
            os.kill(pid, signal.SIGKILL)


def test_sigterm_stops_a_run_like_an_interrupt(tmp_path):
    """SIGTERM mid-run: the children stopped, the run marked interrupted, exit 143, the temp
    and scratch dirs removed, the controller feedback so far recorded."""
    proc = _RunProcess(tmp_path)
    try:
        proc.wait_until(lambda: _count(proc.database, "samples") > 0, "the first samples")
        assert len(_processes_under(proc.temp)) == 2  # the bridge and the mock controller
        proc.popen.send_signal(signal.SIGTERM)
        assert proc.popen.wait(timeout=60) == 143, proc.popen.stderr.read()
        assert _processes_under(proc.temp) == []
        assert os.listdir(proc.temp) == []
        (info,) = list_runs(proc.database)
        assert info.status == "interrupted" and 0 < info.frames < 50 * 60
        assert _count(proc.database, "controller_feedback") > 0
    finally:
        proc.close()


def test_sigkill_of_a_run_ends_its_children_and_the_run_reads_vanished(tmp_path):
    """SIGKILL mid-run, once feedback has been committed: the bridge and the mock controller
    end with their parent, the committed feedback stays, and the run reads as vanished."""
    proc = _RunProcess(tmp_path)
    try:
        proc.wait_until(lambda: _count(proc.database, "controller_feedback") > 0,
                        "controller feedback in the database")
        assert list_runs(proc.database)[0].status == "running"  # feedback came mid-flight
        assert len(_processes_under(proc.temp)) == 2
        proc.popen.kill()
        proc.popen.wait(timeout=30)
        end = time.monotonic() + 30
        while _processes_under(proc.temp) and time.monotonic() < end:
            time.sleep(0.05)
        assert _processes_under(proc.temp) == []
        (info,) = list_runs(proc.database)
        assert info.status == "vanished" and str(proc.popen.pid) in info.message
    finally:
        proc.close()


def test_a_fault_of_the_chain_itself_is_recorded_as_the_runs_end(tmp_path, monkeypatch):
    """An error that is not the run's own (here the robot stage's, raised at frame 30): the
    run is recorded as failed with the error as its event, the motion recorded so far and
    what an observer of the frames had to record are kept, and the error itself reaches the
    caller."""
    from robot.errors import RobotError
    from robot.motion.stage import RobotMotionStage

    real, calls = RobotMotionStage.step, []

    def failing(self, *args):
        calls.append(1)
        if len(calls) == 30:
            raise RobotError("Ruckig failed at t=0.483 s: deliberately")
        return real(self, *args)

    monkeypatch.setattr(RobotMotionStage, "step", failing)
    scenario = tmp_path / "short-final.toml"
    scenario.write_text(SHORT_FINAL)
    out = tmp_path / "fault.db"

    class Watcher:  # an observer of the frames with something to record (the 3-D view's)
        def __call__(self, frame) -> None:
            pass

        def events(self):
            return [(0.25, "view", "the 3-D view's process ended (exit -9) at t = 0.2 s")]

    with pytest.raises(RobotError, match="deliberately"):
        run(str(scenario), load_config(), load_cell(), out, on_frame=Watcher())
    counts, status = _tables(out)
    assert status == [("failed",)]
    assert counts["cues"] == 29 and counts["samples"] >= 29
    db = sqlite3.connect(out)
    events = db.execute("SELECT kind, message FROM events").fetchall()
    db.close()
    assert ("run", "RobotError: Ruckig failed at t=0.483 s: deliberately") in events
    assert ("view", "the 3-D view's process ended (exit -9) at t = 0.2 s") in events


@pytest.mark.skipif(len(os.sched_getaffinity(0)) < 2, reason="one CPU: nothing to share out")
def test_an_offline_run_gives_the_link_one_cpu_and_the_flight_the_others(tmp_path):
    """The bridge and the mock controller take turns on the last CPU; the flight runs on
    the others while it flies, and has them all again afterwards."""
    allowed = os.sched_getaffinity(0)
    seen = {}

    def started(link):
        seen["bridge"] = os.sched_getaffinity(link.bridge.popen.pid)
        seen["controller"] = os.sched_getaffinity(link.controller.popen.pid)

    scenario = tmp_path / "short-final.toml"
    scenario.write_text(SHORT_FINAL)
    run(str(scenario), load_config(), load_cell(), tmp_path / "short.db", on_started=started,
        progress=lambda t, _played: seen.setdefault("flight", os.sched_getaffinity(0)))
    assert seen["bridge"] == seen["controller"] == {max(allowed)}
    assert seen["flight"] == allowed - {max(allowed)}
    assert os.sched_getaffinity(0) == allowed


def test_a_real_time_run_is_played_out_when_its_bridge_rests_without_commands():
    """Offline every command must arrive; in real time (commands best effort) a bridge at
    rest that has had none for QUIET_AFTER has played all that will come; never one that
    still moves."""
    from pipeline.run.scenario_run import QUIET_AFTER, drained
    from robot.link.messages import BridgeStatus

    def status(state, commands, age_s):
        return BridgeStatus(state=state, commands=commands, command_age_ms=age_s * 1000)

    assert drained(status("holding", 100, 0.0), 100, realtime=False)
    assert not drained(status("holding", 99, 60.0), 100, realtime=False)
    assert not drained(status("holding", 99, QUIET_AFTER / 2), 100, realtime=True)
    assert drained(status("holding", 99, QUIET_AFTER * 1.5), 100, realtime=True)
    assert not drained(status("following", 99, QUIET_AFTER * 1.5), 100, realtime=True)
    assert not drained(status("following", 100, 0.0), 100, realtime=False)
    assert not drained(None, 100, realtime=True)


def test_commands_the_bridge_did_not_take_say_what_became_of_them():
    """A real-time run's commands go best effort: those the bridge dropped as late reached
    it; only the rest never did."""
    from pipeline.run.scenario_run import untaken_commands
    from robot.link.messages import BridgeStatus

    assert untaken_commands(BridgeStatus(commands=90, commands_late=7, commands_refused=1),
                            100) == ("10 of 100 joint commands were not taken by the bridge: "
                                     "7 reached it late (dropped), 1 refused, 2 never reached it")
    assert untaken_commands(BridgeStatus(commands=95, commands_late=5), 100) == (
        "5 of 100 joint commands were not taken by the bridge: 5 reached it late (dropped)")
    assert untaken_commands(BridgeStatus(commands=100, commands_late=3), 100) == ""


def test_a_run_clears_the_folders_left_by_runs_that_were_killed(tmp_path, monkeypatch):
    """A run's folder in the temporary directory holds its owner's pid: the next run (here
    one whose link does not start) removes those of processes that are gone, and leaves a
    live one's, one without an owner and anything that is not a folder."""
    import tempfile

    from robot.errors import LinkProcessError
    from robot.link.launcher import LinkProcesses

    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    folders = {}
    for name, owner in (("killed", gone.pid), ("running", os.getpid()), ("unowned", None)):
        folders[name] = tmp_path / f"robocue-run-{name}"
        (folders[name] / "credentials").mkdir(parents=True)
        if owner is not None:
            (folders[name] / "pid").write_text(f"{owner}\n")
    (tmp_path / "robocue-run-file").write_text("not a folder")

    def refused(self):
        raise LinkProcessError("the bridge did not start: deliberately")

    monkeypatch.setattr(LinkProcesses, "start", refused)
    scenario = tmp_path / "short-final.toml"
    scenario.write_text(SHORT_FINAL)
    with pytest.raises(LinkProcessError, match="deliberately"):
        run(str(scenario), load_config(), load_cell(), tmp_path / "never.db")
    assert not folders["killed"].exists()
    assert folders["running"].is_dir() and folders["unowned"].is_dir()
    assert (tmp_path / "robocue-run-file").is_file()
    assert sorted(p.name for p in tmp_path.glob("robocue-run-*")) == [
        "robocue-run-file", "robocue-run-running", "robocue-run-unowned"]



def test_an_offline_runs_progress_follows_the_controller_to_the_end(tmp_path):
    """Offline the controller plays behind the flight: the progress says how far it has
    played, every frame and while it plays the last commands, never ahead of the flight,
    up to (about) the flight's end."""
    scenario = tmp_path / "short-final.toml"
    scenario.write_text(SHORT_FINAL)
    seen = []
    run(str(scenario), load_config(), load_cell(), tmp_path / "p.db",
        progress=lambda t, played: seen.append((t, played)))
    assert all(played is not None and 0.0 <= played <= t + 1e-9 for t, played in seen)
    flown = max(t for t, _ in seen)
    assert seen[-1][1] >= flown - 0.5
    assert [p for _, p in seen] == sorted(p for _, p in seen)


def test_the_progress_bar_shows_what_was_played():
    from pipeline.cli.run import _progress

    assert _progress(12.0, 7.5) == (7.5, "flown to 12 s, played to 8 s")
    assert _progress(12.0, None) == (12.0, "t = 12 s")
