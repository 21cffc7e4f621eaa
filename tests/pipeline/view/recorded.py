"""A run database with the motion tables, made in this process (JSBSim through cueing and
robot motion, no link): what robocue run records, without its processes."""

from __future__ import annotations

from pathlib import Path

from aircraft.flight import fly
from aircraft.jsbsim_model import JSBSimFlightModel
from aircraft.recording import RunRecorder
from aircraft.scenario import load_scenario
from pipeline.chain.motion_chain import MotionChain
from pipeline.chain.recording import MotionRecorder
from pipeline.cueing.config import load_config
from pipeline.cueing.washouts.registry import make_stage
from robot.cell import load_cell
from robot.model.kinematics import RobotModel
from robot.motion.stage import RobotMotionStage


def record(path: Path, scenario: str = "takeoff-rotation", seconds: float = 12.0) -> list:
    """Records ``seconds`` of ``scenario`` into ``path``; returns the chain's frames."""
    chain = MotionChain(make_stage("optimal", load_config()),
                        RobotMotionStage(RobotModel(load_cell())))
    frames = []
    with RunRecorder(path) as runs:
        motion = MotionRecorder(runs)

        def on_frame(sample, _phase):
            frames.append(chain.step(sample))
            motion.frame(frames[-1])

        fly(load_scenario(scenario), JSBSimFlightModel, recorder=runs, on_frame=on_frame,
            until=seconds)
        motion.close()
    return frames
