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


@pytest.mark.jsbsim
def test_a_held_frame_takes_the_head_back_to_neutral(fly_jsbsim):
    """After a take-off roll, frames held at the neutral cue: published, costed for the
    robot stage and the publisher only, the head back at its neutral pose."""
    from pipeline.live.flight import held_cue

    samples = fly_jsbsim("takeoff-rotation").samples[:600]
    cell = load_cell()
    model = RobotModel(cell)
    published = []
    chain = MotionChain(make_stage("optimal", load_config()), RobotMotionStage(model),
                        published.append)
    for s in samples:
        chain.step(s)
    neutral = model.pose(cell.neutral, "head")

    def turned(pose):  # the head's rotation from neutral [deg]
        cos = (np.trace(neutral[:3, :3].T @ pose[:3, :3]) - 1) / 2
        return np.degrees(np.arccos(np.clip(cos, -1, 1)))

    assert turned(model.pose(chain.robot.target, "head")) > 2  # the roll tilted the head
    count = len(published)
    held = [chain.hold(samples[-1], held_cue(samples[-1].t)) for _ in range(300)]
    assert len(published) == count + 300
    assert all(f.costs[:2] == (0.0, 0.0) and min(f.costs[2:]) >= 0 for f in held)
    back = model.pose(published[-1].positions[-1], "head")
    assert np.abs(back[:3, 3] - neutral[:3, 3]).max() < 1e-3 and turned(back) < 0.1
