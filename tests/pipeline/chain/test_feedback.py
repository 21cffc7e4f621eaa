"""The controller's feedback during a run: every readable state recorded, every unreadable
one counted and named, none of them lost silently."""

import math
import sqlite3

import numpy as np
import pytest

from aircraft.recording import RunRecorder
from pipeline.chain.feedback import ControllerFeedback
from pipeline.chain.recording import MotionRecorder
from robot.link.messages import JointState, Stamper


def _state(t=1.0, positions=(0.5, 0.0, 0.1, -0.1, 0.0, 0.7, 0.0), schema_ok=True) -> bytes:
    message = Stamper().stamp(JointState())
    if not schema_ok:
        message.schema += 1
    message.controller_time = t
    message.positions.extend(positions)
    message.motors_on = True
    message.mci_state = "running"
    return message.SerializeToString()


@pytest.mark.parametrize("data, fault", [
    (b"\xff\xff\xff", "cannot decode"),
    (_state(schema_ok=False), "schema"),
    (_state(positions=(0.0,) * 6), "6 positions, expected 7"),
    (_state(positions=(0.0,) * 8), "8 positions, expected 7"),
    (_state(t=math.nan), "non-finite"),
    (_state(positions=(0.0, 0.0, math.inf, 0.0, 0.0, 0.0, 0.0)), "non-finite"),
], ids=["garbage", "schema", "6 axes", "8 axes", "nan time", "inf position"])
def test_an_unreadable_state_is_counted_named_and_not_recorded(tmp_path, data, fault):
    path = tmp_path / "run.db"
    with RunRecorder(path) as runs:
        runs.begin("test", "mock", 60, 120, False)
        motion = MotionRecorder(runs)
        feedback = ControllerFeedback(motion)
        feedback.take(_state(t=0.5))
        feedback.take(data)
        feedback.take(data)
        feedback.take(_state(t=0.504))
        motion.close()
    assert feedback.unreadable == 2 and fault in feedback.first_fault
    assert feedback.positions()[:, 0].tolist() == [0.5, 0.504]
    db = sqlite3.connect(path)
    rows = db.execute("SELECT t, track, q6 FROM controller_feedback ORDER BY t").fetchall()
    db.close()
    assert rows == [(0.5, 0.5, 0.0), (0.504, 0.5, 0.0)]


def test_readable_states_are_kept_in_order_with_every_axis(tmp_path):
    with RunRecorder(tmp_path / "run.db") as runs:
        runs.begin("test", "mock", 60, 120, False)
        motion = MotionRecorder(runs)
        feedback = ControllerFeedback(motion)
        assert feedback.positions() is None
        for k in range(5):
            feedback.take(_state(t=k * 0.004, positions=np.arange(7) + k))
        motion.close()
    kept = feedback.positions()
    assert kept.shape == (5, 8) and feedback.unreadable == 0
    assert np.array_equal(kept[:, 1:], np.arange(7) + np.arange(5)[:, None])
