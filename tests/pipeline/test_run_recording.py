"""The motion side of a run database is written only into robocue's own databases."""

import sqlite3

import pytest

from aircraft.errors import RecordingError
from pipeline.run_recording import MotionRecorder


def test_another_programs_database_is_refused_before_anything_is_written(tmp_path):
    path = tmp_path / "other.db"
    db = sqlite3.connect(path)
    db.execute("CREATE TABLE contacts (name TEXT)")
    db.commit()
    db.close()
    before = path.read_bytes()
    with pytest.raises(RecordingError, match="another program"):
        MotionRecorder(path, 1)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["other.db"]
