"""The motion side of a run database: written through the run recorder's one connection,
only into robocue's own databases, each batch once."""

import os
import sqlite3
import threading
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
        MotionRecorder(RunRecorder(path))
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["other.db"]


def _handles(path) -> int:
    """How many of this process's open files are the database ``path``."""
    fds = "/proc/self/fd"
    return sum(1 for fd in os.listdir(fds)
               if os.path.realpath(os.path.join(fds, fd)) == os.path.realpath(path))


def test_the_run_and_motion_sides_share_one_connection(tmp_path):
    """One writer holds the file: an event from another thread waits for a motion batch under
    way and is written after it (no lock between two connections of one process to time
    out), and a reader sees both."""
    path = tmp_path / "run.db"
    with RunRecorder(path) as runs:
        motion = MotionRecorder(runs, batch=1)
        assert _handles(path) == 1
        runs.begin("test", "mock", 60, 120, False)
        other = threading.Thread(target=runs.event, args=(0.0, "note", "from another thread"))
        with runs.transaction() as db:  # a motion batch under way: the event waits for it
            db.execute("INSERT INTO stage_costs VALUES (?, 99, 0, 0, 0, 0)", (runs.run_id,))
            other.start()
            other.join(timeout=0.2)
            assert other.is_alive()
        other.join(timeout=10)
        assert not other.is_alive()
        motion.frame(_frame(1))
        motion.close()
        runs.finish("completed")
    db = sqlite3.connect(path)
    assert db.execute("SELECT COUNT(*) FROM events").fetchone()[0] == 1
    assert db.execute("SELECT COUNT(*) FROM stage_costs").fetchone()[0] == 2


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
        real = runs._db
        runs._db = (_InterruptedOnce(real, at=2) if when == "in the middle"
                    else InterruptedAfterCommit(real))
        with pytest.raises(KeyboardInterrupt):
            for k in range(10):
                motion.frame(_frame(k))
        runs._db = real
        motion.close()
        runs.finish("interrupted", "stopped")
    db = sqlite3.connect(path)
    counts = [db.execute(f"SELECT COUNT(*) FROM {t}").fetchone()[0]
              for t in ("cues", "joint_commands", "controller_feedback", "stage_costs")]
    assert counts == [10, 40, 2, 10]
