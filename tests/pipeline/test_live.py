"""robocue live: 60 s in real time with a scripted pilot over Zenoh, through the bridge and
the mock controller: few late frames, no fault, pause and resume honoured."""

import tempfile
import threading
import time
from pathlib import Path

import pytest

from pipeline.algorithms import make_stage
from pipeline.chain import MotionChain
from pipeline.cueing_config import load_config
from pipeline.live import live
from robot.cell import load_cell
from robot.link_messages import PilotControls, Stamper
from robot.model import RobotModel
from robot.motion_stage import RobotMotionStage
from robot.zenoh_session import open_session

pytestmark = [pytest.mark.jsbsim, pytest.mark.hil]


def test_sixty_seconds_live_with_a_scripted_pilot():
    chain = MotionChain(make_stage("optimal", load_config()),
                        RobotMotionStage(RobotModel(load_cell())))
    stop = threading.Event()
    paused_frames = []
    threads = []

    def pilot(link):
        def fly():
            session = open_session(link.config)
            publisher = session.declare_publisher(link.keys.pilot_controls)
            stamper, start, sent = Stamper(), time.monotonic(), set()
            while not stop.is_set():
                t = time.monotonic() - start
                message = stamper.stamp(PilotControls())
                message.throttle.append(1.0 if t > 1 else 0.0)
                message.brakes = 1.0 if t < 2 else 0.0
                message.elevator = -0.25 if t > 14 else 0.0
                message.gear_down = True
                for at, command in ((30.0, "pause"), (36.0, "resume")):
                    if t >= at and command not in sent:
                        message.command = command
                        sent.add(command)
                publisher.put(message.SerializeToString())
                time.sleep(0.02)
            publisher.undeclare()
            session.close()

        thread = threading.Thread(target=fly, daemon=True)
        thread.start()
        threads.append(thread)

    with tempfile.TemporaryDirectory() as directory:
        outcome = live(chain, "c172p", "LROP/08R", 60.0, Path(directory), stop,
                       on_started=pilot, on_frame=lambda k, paused: paused_frames.append(paused))
    stop.set()
    for thread in threads:
        thread.join(timeout=10)  # its Zenoh session closed before the test ends
    assert outcome.frames == 3600
    assert outcome.late_frames < 0.005 * outcome.frames, outcome
    assert outcome.controller_faults == 0 and outcome.controls_refused == 0
    assert outcome.pauses == 1 and 300 <= sum(paused_frames) <= 400  # about 6 s paused
    assert outcome.controls_received > 2000
