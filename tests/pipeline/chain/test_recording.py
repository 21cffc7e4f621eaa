"""The motion side of a run database is written only into robocue's own databases."""

import sqlite3
from types import SimpleNamespace

import numpy as np
import pytest

from aircraft.errors import RecordingError
from aircraft.recording import RunRecorder
from pipeline.chain.recording import MotionRecorder
from robot.joint_command import JointCommand


def test_another_programs_database_is_refused_before_anything_is_written(tmp_path):
    path = tmp_path / "other.db"
    db = sqlite3.connect(path)
    db.execute("CREATE TABLE contacts (name TEXT)")
    db.commit()
    db.close()
    before = path.read_bytes()
    with pytest.raises(RecordingError, match="another program"):
        MotionRecorder(SimpleNamespace(path=path, run_id=1))
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["other.db"]


def _frame(k: int):
    """The parts of a chain frame the recorder writes (frame k, four setpoints)."""
    cue = SimpleNamespace(position=np.zeros(3), attitude=np.zeros(3),
                          sensed_aircraft=np.zeros(6), sensed_simulator=np.zeros(6))
    command = JointCommand(k / 60, 0.004, np.zeros((4, 7)), np.zeros((4, 7)), np.zeros((4, 7)))
    return SimpleNamespace(sample=SimpleNamespace(t=k / 60), cue=cue,
                           motion=SimpleNamespace(command=command), costs=(0.0, 0.0, 0.0, 0.0))


@pytest.mark.parametrize("when", ["in the middle", "just after the commit"])
def test_an_interrupt_during_a_batch_writes_it_once(tmp_path, when):
    """Ctrl-C or SIGTERM between a batch's cues and its commands (the batch is rolled back
    and written whole by the flush of the clean stop), or just after its commit (it is in
    the database, and the clean stop does not write it again): each row once, feedback too."""
    from tests.aircraft.test_recording import InterruptedAfterCommit, _InterruptedOnce

    path = tmp_path / "run.db"
    with RunRecorder(path) as runs:
        motion = MotionRecorder(runs, batch=10)
        motion.feedback(0.0, np.zeros(7), True, "running")  # before the run began: kept for it
        runs.begin("test", "mock", 60, 120, False)
        motion.feedback(0.0, np.zeros(7), True, "running")
        real = motion._db
        motion._db = (_InterruptedOnce(real, at=2) if when == "in the middle"
                      else InterruptedAfterCommit(real))
        with pytest.raises(KeyboardInterrupt):
            for k in range(10):
                motion.frame(_frame(k))
        motion._db = real
        motion.close()
        runs.finish("interrupted", "stopped")
    db = sqlite3.connect(path)
    counts = [db.execute(f"SELECT COUNT(*) FROM {t}").fetchone()[0]
              for t in ("cues", "joint_commands", "controller_feedback", "stage_costs")]
    assert counts == [10, 40, 2, 10]
