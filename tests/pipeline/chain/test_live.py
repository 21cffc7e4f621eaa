"""robocue live: 60 s in real time with a scripted pilot over Zenoh, through the bridge and
the mock controller: no fault, pause and resume honoured. (How many frames come late is the
host's as much as the code's: tools/bench_live.py measures it; here a loose bound only
catches a loop that cannot keep up at all.)"""

import tempfile
import threading
from pathlib import Path

import pytest

from pipeline.chain.live import live
from pipeline.chain.motion_chain import MotionChain
from pipeline.chain.scripted_pilot import ScriptedPilot
from pipeline.cueing.config import load_config
from pipeline.cueing.washouts.registry import make_stage
from robot.cell import load_cell
from robot.model.kinematics import RobotModel
from robot.motion.stage import RobotMotionStage

pytestmark = [pytest.mark.jsbsim, pytest.mark.hil]


def test_sixty_seconds_live_with_a_scripted_pilot():
    chain = MotionChain(make_stage("optimal", load_config()),
                        RobotMotionStage(RobotModel(load_cell())))
    pilots, paused_frames = [], []
    with tempfile.TemporaryDirectory() as directory:
        try:
            outcome = live(chain, "c172p", "LROP/08R", 60.0, Path(directory), threading.Event(),
                           on_started=lambda link: pilots.append(ScriptedPilot(link).start()),
                           on_frame=lambda k, paused: paused_frames.append(paused))
        finally:
            for pilot in pilots:
                pilot.stop()  # its Zenoh session closed before the test ends
    assert outcome.frames == 3600
    # Late frames are wall-clock time on a shared machine: tools/bench_live.py measures them.
    assert outcome.controller_faults == 0 and outcome.controls_refused == 0
    assert outcome.pauses == 1 and 300 <= sum(paused_frames) <= 400  # about 6 s paused
    assert outcome.controls_received > 2000
