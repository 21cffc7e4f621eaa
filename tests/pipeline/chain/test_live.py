"""robocue live in real time (20 s; ROBOCUE_SOAK_SECONDS longer) with a scripted pilot over
Zenoh, through the bridge and the mock controller: no fault, pause and resume honoured. (How
many frames come late is the host's as much as the code's: tools/bench_live.py measures it.)"""

import math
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
from tests.soak import soak_seconds

SOAK_SECONDS = soak_seconds(20.0)

pytestmark = [pytest.mark.jsbsim, pytest.mark.hil]


def test_a_live_flight_with_a_scripted_pilot():
    """SOAK_SECONDS live (20 s bounded, ROBOCUE_SOAK_SECONDS=60 the full minute): a take-off
    with a pause of a tenth of the flight from half-way."""
    seconds = SOAK_SECONDS
    pause = (seconds / 2, "pause"), (seconds / 2 + seconds / 10, "resume")
    paused = seconds / 10 * 60  # frames
    chain = MotionChain(make_stage("optimal", load_config()),
                        RobotMotionStage(RobotModel(load_cell())))
    pilots, paused_frames = [], []
    with tempfile.TemporaryDirectory() as directory:
        try:
            outcome = live(chain, "c172p", "LROP/08R", seconds, Path(directory), threading.Event(),
                           on_started=lambda link: pilots.append(
                               ScriptedPilot(link, commands=pause).start()),
                           on_frame=lambda k, paused: paused_frames.append(paused))
        finally:
            for pilot in pilots:
                pilot.stop()  # its Zenoh session closed before the test ends
    assert outcome.frames == math.ceil(seconds * 60 - 1e-9)
    # Late frames are wall-clock time on a shared machine: tools/bench_live.py measures them.
    assert outcome.controller_faults == 0 and outcome.controls_refused == 0
    # The pause's edges move with delivery delays and host stalls: at least 40 frames of slack.
    slack = max(0.17 * paused, 40)
    assert outcome.pauses == 1 and paused - slack <= sum(paused_frames) <= paused + slack
    assert outcome.controls_received > 33 * seconds  # the pilot's 50 Hz, most of it
