"""The delivered motion: a robot that follows the cue delivers it; one that stands still
delivers nothing, and the measure says so channel by channel."""

import numpy as np
import pytest

from pipeline.cueing import omct
from pipeline.cueing.config import load_config
from pipeline.cueing.metrics import evaluate
from pipeline.cueing.washouts.registry import make_stage
from pipeline.run.delivered import commanded_motion, delivered_motion
from robot.cell import load_cell
from robot.joint_command import JointCommand
from robot.model.kinematics import RobotModel
from robot.motion.stage import RobotMotionStage


@pytest.fixture(scope="module")
def surge():
    """A 1 rad/s surge sinusoid of 1 m/s² (felt: above the otolith threshold) through the
    optimal washout, and the robot stage's commands for it."""
    config = load_config()
    test = omct.omct_test("surge")
    samples = omct.samples(test, 1.0)
    for k, s in enumerate(samples):  # five times the OMCT amplitude
        samples[k] = type(s)(**{**{f: getattr(s, f) for f in s.__slots__}, "fx": 5 * s.fx})
    series = make_stage("optimal", config).run(samples)
    model = RobotModel(load_cell())
    stage = RobotMotionStage(model)
    commands = [stage.step(float(series.t[k]), series.position[k], series.cue(k).rotation()).command
                for k in range(len(series))]
    return config, series, model, commands


def test_a_robot_that_follows_the_cue_delivers_it(surge):
    config, series, model, commands = surge
    delivered = delivered_motion(commanded_motion(model, commands), series, config)
    x = delivered.channels["x"]
    requested = evaluate(series, config.vestibular.thresholds, config.budget,
                         config.tilt_rate_limit, 1 / 60).channels["x"]
    assert x.correlation_with_cue > 0.99
    # Against the aircraft: the cue's own false cues and reversals (its phase at 1 rad/s),
    # none added by the robot beyond the setpoints' frame of delay: each false cue at most a
    # frame longer, and one more where the cue grazes the threshold (0.170 against 0.175
    # m/s², one frame).
    assert x.reversals == requested.reversals
    assert requested.false_cues <= x.false_cues <= requested.false_cues + 1
    assert x.false_cue_s <= requested.false_cue_s + (requested.false_cues + 1) / 60 + 1e-9
    # What is left is the setpoints' delay of a frame (17 ms) and the first seconds from
    # rest.
    assert delivered.specific_force_difference_rms_m_s2 < 0.03
    assert delivered.largest_position_deviation_m < 0.008


def test_a_robot_that_stands_still_delivers_nothing(surge):
    config, series, model, commands = surge
    still = [JointCommand(c.t, c.cycle, np.tile(model.cell.neutral, (len(c), 1)),
                          np.zeros((len(c), 7)), np.zeros((len(c), 7))) for c in commands]
    delivered = delivered_motion(commanded_motion(model, still), series, config)
    x = delivered.channels["x"]
    assert np.isnan(x.correlation_with_cue) and x.missing_cues > 0
    assert delivered.largest_position_deviation_m == pytest.approx(
        np.linalg.norm(series.position, axis=1).max(), rel=0.01)
    assert delivered.specific_force_difference_rms_m_s2 > 0.3
