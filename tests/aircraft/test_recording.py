"""Run databases: what is recorded reads back exactly; a killed writer loses at most a batch."""

import sqlite3

import pytest

from aircraft.errors import RecordingError
from aircraft.flight_model import InitialCondition
from aircraft.mock_model import MockFlightModel, MotionScript
from aircraft.recording import RunRecorder, list_runs, read_events, read_run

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
