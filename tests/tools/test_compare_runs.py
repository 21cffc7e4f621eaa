"""tools/compare_runs.py: the same recording twice is identical; one setpoint moved is not."""

import shutil
import sqlite3

import numpy as np

from aircraft.recording import RunRecorder
from pipeline.chain.recording import MotionRecorder
from tests.pipeline.chain.test_recording import _frame
from tools.compare_runs import main


def _database(path, nudge=0.0):
    with RunRecorder(path) as runs:
        runs.begin("test", "mock", 60, 120, False)
        motion = MotionRecorder(runs, batch=5)
        for k in range(12):
            motion.frame(_frame(k))
        motion.close()
    if nudge:
        db = sqlite3.connect(path)
        with db:
            db.execute("UPDATE joint_commands SET q3 = q3 + ? WHERE rowid = 7", (nudge,))
        db.close()


def test_identical_recordings_compare_equal_and_a_moved_setpoint_does_not(tmp_path, capsys):
    _database(tmp_path / "a.db")
    shutil.copy(tmp_path / "a.db", tmp_path / "b.db")
    assert main([str(tmp_path / "a.db"), str(tmp_path / "b.db")]) == 0
    assert capsys.readouterr().out.count("identical") == 2
    _database(tmp_path / "c.db", nudge=float(np.spacing(1.0)))
    assert main([str(tmp_path / "a.db"), str(tmp_path / "c.db")]) == 1
    out = capsys.readouterr().out
    assert "joint_commands: 48 and 48 rows, different from row" in out and "cues: 12 rows, identical" in out
