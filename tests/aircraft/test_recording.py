"""Run databases: what is recorded reads back exactly; a killed writer loses at most a batch."""

import os
import sqlite3
import subprocess
import sys

import pytest

from aircraft.errors import RecordingError
from aircraft.flight_model import Controls, InitialCondition
from aircraft.mock_model import MockFlightModel, MotionScript
from aircraft.recording import (
    RunRecorder,
    check_run_database,
    list_runs,
    read_controls,
    read_events,
    read_run,
)

IC = InitialCondition(lat=0.7778, lon=0.4551, terrain_msl=95.7, heading=1.4655,
                      alt_agl=300.0, airspeed=50.0, ground=False)


def _samples(n):
    model = MockFlightModel(MotionScript.sine(0, 1.0, 0.5))
    out = [model.start(IC)]
    out += [model.step(model.trim_controls()) for _ in range(n - 1)]
    return out


def test_round_trip(tmp_path):
    """Samples, run metadata and events read back exactly as written."""
    samples = _samples(150)
    with RunRecorder(tmp_path / "run.db") as rec:
        run_id = rec.begin("test", "mock", 60, 120, False)
        for s in samples:
            rec.append(s)
        rec.event(1.0, "phase", "climb")
        rec.finish("completed")
    info, back = read_run(tmp_path / "run.db")
    assert info.id == run_id and info.status == "completed" and info.frames == 150
    assert info.frame_rate_hz == 60 and info.integration_rate_hz == 120
    assert info.software_version
    assert back == samples
    assert read_events(tmp_path / "run.db", run_id) == [(1.0, "phase", "climb")]


def test_controls_round_trip(tmp_path):
    """The controls recorded before a frame read back under that frame, one to four engines."""
    samples = _samples(130)
    flown = [Controls(elevator=-0.1 * (k % 3), aileron=0.007 * k, rudder=-0.5, steer=0.2,
                      throttle=(0.5,) * (1 + k % 4), flaps=0.25, gear_down=k % 2 == 0,
                      brakes=0.0 if k else 1.0) for k in range(len(samples) - 1)]
    with RunRecorder(tmp_path / "run.db") as rec:
        run_id = rec.begin("test", "mock", 60, 120, False)
        rec.append(samples[0])
        for s, c in zip(samples[1:], flown, strict=True):
            rec.controls(c)
            rec.append(s)
        rec.finish("completed")
    assert read_controls(tmp_path / "run.db", run_id) == list(enumerate(flown, start=1))


def test_wal_mode_and_batched_commits(tmp_path):
    """A second reader sees every full batch while the writer is still open (WAL)."""
    path = tmp_path / "run.db"
    rec = RunRecorder(path, batch=60)
    rec.begin("test", "mock", 60, 120, False)
    for s in _samples(130):
        rec.append(s)
    reader = sqlite3.connect(path)
    assert reader.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    assert reader.execute("SELECT COUNT(*) FROM samples").fetchone()[0] == 120
    reader.close()
    rec.close()


def test_killed_writer_leaves_a_readable_run(tmp_path):
    """Without finish() or close() (a killed process), the committed frames are intact."""
    path = tmp_path / "run.db"
    rec = RunRecorder(path, batch=60)
    rec.begin("test", "mock", 60, 120, False)
    for s in _samples(100):
        rec.append(s)
    # Abandon the connection as a killed process would: no flush, no close.
    rec._db = None
    info, back = read_run(path)
    assert info.status == "running"
    assert len(back) == 60


def test_several_runs_latest_by_default(tmp_path):
    path = tmp_path / "run.db"
    for name in ("first", "second"):
        with RunRecorder(path) as rec:
            rec.begin(name, "mock", 60, 120, False)
            for s in _samples(10):
                rec.append(s)
            rec.finish("completed")
    assert [r.scenario for r in list_runs(path)] == ["first", "second"]
    assert read_run(path)[0].scenario == "second"
    assert read_run(path, 1)[0].scenario == "first"
    with pytest.raises(RecordingError, match="no run 7"):
        read_run(path, 7)


def test_not_a_run_database(tmp_path):
    other = tmp_path / "other.db"
    sqlite3.connect(other).execute("CREATE TABLE x (y)").connection.commit()
    with pytest.raises(RecordingError, match="not a robocue run database"):
        read_run(other)
    with pytest.raises(RecordingError, match="no such run database"):
        read_run(tmp_path / "missing.db")


def _other_program_database(path):
    db = sqlite3.connect(path)
    db.execute("CREATE TABLE contacts (name TEXT, phone TEXT)")
    db.execute("INSERT INTO contacts VALUES ('a', '1')")
    db.commit()
    db.close()


@pytest.mark.parametrize("make, message", [
    (lambda p: p.write_text("name,phone\na,1\n"), "not SQLite"),
    (_other_program_database, r"another program \(tables: contacts\)"),
    # Robocue's table names without robocue's schema version are still not robocue's.
    (lambda p: sqlite3.connect(p).execute("CREATE TABLE runs (id)").connection.commit(),
     r"another program \(tables: runs\)"),
])
def test_a_file_that_is_not_a_run_database_is_never_written(tmp_path, make, message):
    """Refused before it is opened for writing: same bytes, no WAL switch, no journal."""
    path = tmp_path / "other.db"
    make(path)
    before = path.read_bytes()
    with pytest.raises(RecordingError, match=message):
        RunRecorder(path)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["other.db"]


def test_robocue_databases_new_and_existing_are_accepted(tmp_path):
    path = tmp_path / "run.db"
    check_run_database(path)
    for _ in range(2):
        with RunRecorder(path) as rec:
            rec.begin("test", "mock", 60, 120, False)
        check_run_database(path)
    assert len(list_runs(path)) == 2


WRITER = """\
import sys
from aircraft.recording import RunRecorder
recorder = RunRecorder(sys.argv[1])
recorder.begin("test", "mock", 60, 120, False)
print("begun", flush=True)
sys.stdin.read()
"""


def test_a_run_whose_writer_was_killed_reads_vanished(tmp_path):
    """A writer killed with SIGKILL leaves its run 'running' in the database: read back, it
    is 'vanished', naming the process, while a live writer's run reads 'running'."""
    path = tmp_path / "run.db"
    writer = subprocess.Popen([sys.executable, "-c", WRITER, str(path)], stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE, text=True)
    try:
        assert writer.stdout.readline() == "begun\n"
        (info,) = list_runs(path)
        assert info.status == "running" and info.pid == writer.pid
    finally:
        writer.kill()
        writer.wait(timeout=10)
        writer.stdin.close()
        writer.stdout.close()
    (info,) = list_runs(path)
    assert info.status == "vanished" and f"pid {writer.pid} " in info.message
    assert read_run(path)[0].status == "vanished"


def test_a_database_without_writer_columns_reads_and_gains_them(tmp_path):
    """A database of schema version 1 (runs without pid and host) reads as before; writing a
    new run into it adds the columns."""
    path = tmp_path / "old.db"
    with RunRecorder(path) as rec:
        rec.begin("old", "mock", 60, 120, False)
    db = sqlite3.connect(path)
    db.execute("ALTER TABLE runs DROP COLUMN pid")
    db.execute("ALTER TABLE runs DROP COLUMN host")
    db.commit()
    db.close()
    (old,) = list_runs(path)
    assert old.status == "running" and old.pid is None  # whose it was cannot be told
    with RunRecorder(path) as rec:
        rec.begin("new", "mock", 60, 120, False)
        rec.finish("completed")
    assert [(r.scenario, r.pid) for r in list_runs(path)] == [("old", None), ("new", os.getpid())]


class _InterruptedOnce:
    """A database connection whose ``at``-th execute or executemany raises
    KeyboardInterrupt, as Ctrl-C or SIGTERM arriving in the middle of a write does."""

    def __init__(self, db, at: int):
        self._db, self._left = db, at

    def _tick(self) -> None:
        self._left -= 1
        if self._left == 0:
            raise KeyboardInterrupt

    def execute(self, *args):
        self._tick()
        return self._db.execute(*args)

    def executemany(self, *args):
        self._tick()
        return self._db.executemany(*args)

    def __enter__(self):
        return self._db.__enter__()

    def __exit__(self, *exc):
        return self._db.__exit__(*exc)

    def __getattr__(self, name):
        return getattr(self._db, name)


class InterruptedAfterCommit(_InterruptedOnce):
    """A connection whose first transaction commits and then raises KeyboardInterrupt, as a
    signal arriving just after the commit, before the writer has taken note, does."""

    def __init__(self, db):
        super().__init__(db, at=-1)
        self._done = False

    def __exit__(self, *exc):
        result = self._db.__exit__(*exc)
        if not self._done and exc[0] is None:
            self._done = True
            raise KeyboardInterrupt
        return result


def test_an_interrupt_just_after_a_batch_is_committed_writes_it_once(tmp_path):
    """The batch is in the database when the interrupt arrives: the clean stop does not
    write it again (no duplicate frame, no integrity error), and nothing is lost."""
    path = tmp_path / "run.db"
    rec = RunRecorder(path, batch=60)
    rec.begin("test", "mock", 60, 120, False)
    real = rec._db
    rec._db = InterruptedAfterCommit(real)
    with pytest.raises(KeyboardInterrupt):
        for s in _samples(90):
            rec.append(s)
    rec._db = real
    rec.finish("interrupted", "stopped")
    rec.close()
    info, back = read_run(path)
    assert len(back) == 60 == info.frames and [s.t for s in back] == sorted({s.t for s in back})


def test_an_interrupt_in_the_middle_of_a_batch_loses_nothing_and_locks_nothing(tmp_path):
    """Interrupted between the batch's samples and its run update: the half-written batch is
    rolled back, the clean stop writes it whole (no duplicate), and another writer of the
    same file is not locked out."""
    path = tmp_path / "run.db"
    rec = RunRecorder(path, batch=60)
    rec.begin("test", "mock", 60, 120, False)
    real = rec._db
    rec._db = _InterruptedOnce(real, at=2)
    with pytest.raises(KeyboardInterrupt):
        for s in _samples(90):
            rec.append(s)
    rec._db = real
    other = sqlite3.connect(path, timeout=1)
    other.execute("CREATE TABLE IF NOT EXISTS probe (x)")  # not locked by the writer
    other.commit()
    other.close()
    rec.finish("interrupted", "stopped")
    rec.close()
    info, back = read_run(path)
    assert info.status == "interrupted" and len(back) == 60 == info.frames
