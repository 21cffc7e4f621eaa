"""A run's motion read back as the view replays it."""

import numpy as np
import pytest

from aircraft.errors import RecordingError
from aircraft.flight import fly
from aircraft.mock_model import MockFlightModel, MotionScript
from aircraft.recording import RunRecorder
from aircraft.scenario import load_scenario
from pipeline.chain.recorded_motion import read_motion
from tests.pipeline.view.recorded import record


@pytest.mark.jsbsim
def test_the_motion_reads_back_frame_by_frame(tmp_path):
    frames = record(tmp_path / "run.db", seconds=3.0)
    motion = read_motion(tmp_path / "run.db")
    assert motion.run.scenario == "takeoff-rotation" and len(motion.t) == len(frames) == 181
    assert motion.t.tolist() == [f.sample.t for f in frames]
    # The setpoint in force at each frame: the last sent for a time at or before it.
    times = np.concatenate([f.motion.command.t + f.motion.command.cycle
                            * np.arange(len(f.motion.command)) for f in frames])
    setpoints = np.concatenate([f.motion.command.positions for f in frames])
    expected = [setpoints[max(int(np.searchsorted(times, t, side="right")) - 1, 0)]
                for t in motion.t]
    assert np.array_equal(motion.axes, np.array(expected))
    # The live view's follower takes the same, from the frames as they come.
    from robot.joint_command import in_force

    live = [in_force(f.sample.t, [p.motion.command for p in frames[max(k - 1, 0):k + 1]])
            for k, f in enumerate(frames)]
    assert np.array_equal(motion.axes, np.array(live))
    assert np.array_equal(motion.sensed_aircraft, [f.cue.sensed_aircraft for f in frames])
    assert np.array_equal(motion.sensed_simulator, [f.cue.sensed_simulator for f in frames])


def test_a_flight_without_motion_is_refused(tmp_path):
    with RunRecorder(tmp_path / "fly.db") as runs:
        fly(load_scenario("takeoff-rotation"), lambda n: MockFlightModel(MotionScript.level()),
            recorder=runs, until=1.0)
    with pytest.raises(RecordingError, match="holds no robot motion"):
        read_motion(tmp_path / "fly.db")
    with pytest.raises(RecordingError, match="no run 7"):
        read_motion(tmp_path / "fly.db", 7)
