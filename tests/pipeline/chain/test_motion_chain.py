"""The motion chain in one process: every frame cued, moved and published, with its costs."""

import numpy as np
import pytest

from pipeline.chain.motion_chain import STAGES, MotionChain
from pipeline.cueing.config import load_config
from pipeline.cueing.washouts.registry import make_stage
from robot.cell import load_cell
from robot.model.kinematics import RobotModel
from robot.motion.stage import RobotMotionStage


@pytest.mark.jsbsim
def test_every_frame_goes_through_every_stage(fly_jsbsim):
    samples = fly_jsbsim("takeoff-rotation").samples
    cell = load_cell()
    published = []
    chain = MotionChain(make_stage("optimal", load_config()), RobotMotionStage(RobotModel(cell)),
                        published.append)
    frames = [chain.step(s, flight_cost=1e-4) for s in samples]
    assert len(frames) == len(published) == len(samples)
    costs = np.array([f.costs for f in frames])
    assert costs.shape == (len(samples), len(STAGES)) and np.all(costs >= 0)
    assert np.all(costs[:, 0] == 1e-4) and all(f.total >= 1e-4 for f in frames)
    positions = np.vstack([c.positions for c in published])
    assert np.all(positions >= cell.lower) and np.all(positions <= cell.upper)
    # The setpoints keep pace with the frames: 250 a second at 60 frames a second.
    assert abs(len(positions) * 0.004 - len(samples) / 60) <= 0.004
    assert all(f.motion.reached for f in frames)
