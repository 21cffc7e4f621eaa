"""The chain spread over processes, linked only by Zenoh: robocue fly --publish, robocue
motion, and a listener standing in for the bridge, on loopback. Flown in real time (motion
keeps about a second of frames and drops the oldest beyond), the joint commands are the ones
the single-process chain makes."""

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from aircraft.recording import read_run
from pipeline.chain.motion_chain import MotionChain
from pipeline.cueing.config import load_config
from pipeline.cueing.washouts.registry import make_stage
from robot.cell import load_cell
from robot.link.config import load_link
from robot.link.messages import decode_joint_command
from robot.link.zenoh_session import Keys, open_session
from robot.model.kinematics import RobotModel
from robot.motion.stage import RobotMotionStage
from tests.robot.link.bridge_support import loopback_link

ROOT = Path(__file__).resolve().parents[3]
pytestmark = [pytest.mark.jsbsim, pytest.mark.hil]


def _robocue(*args):
    return subprocess.Popen([sys.executable, "-m", "pipeline.cli", *args], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def test_fly_and_motion_as_processes_give_the_single_process_commands(tmp_path):
    path = loopback_link(tmp_path, "d")
    config = load_link(path)
    listener = open_session(config, listen=True)  # where the bridge would be
    received = []
    subscriber = listener.declare_subscriber(
        Keys.of(config).joint_command, lambda s: received.append(s.payload.to_bytes()))
    motion = _robocue("motion", "--link", str(path))
    try:
        line = motion.stdout.readline()
        if "warning" in line:  # this loopback link is insecure, explicitly
            line = motion.stdout.readline()
        assert "motion:" in line
        time.sleep(1.0)
        database = tmp_path / "takeoff.db"
        flight = subprocess.run([sys.executable, "-m", "pipeline.cli", "fly", "takeoff-rotation",
                                 "--publish", "--link", str(path), "--out", str(database),
                                 "--realtime", "--duration", "5"],
                                cwd=ROOT, capture_output=True, text=True, timeout=120)
        assert flight.returncode == 0, flight.stdout + flight.stderr
        _, samples = read_run(database)
        deadline = time.monotonic() + 60
        while len(received) < len(samples) and time.monotonic() < deadline:
            time.sleep(0.1)
    finally:
        motion.send_signal(signal.SIGTERM)
        output, _ = motion.communicate(timeout=20)
        subscriber.undeclare()
        listener.close()

    counts = json.loads(output.strip().splitlines()[-1])
    assert counts == {"frames": len(samples), "refused": 0, "stale": 0, "jump": 0, "retimed": 0,
                      "dropped": 0}
    assert len(received) == len(samples)
    distributed = np.vstack([decode_joint_command(m).command.positions for m in received])
    chain = MotionChain(make_stage("optimal", load_config()), RobotMotionStage(RobotModel(load_cell())))
    single = np.vstack([chain.step(s).motion.command.positions for s in samples])
    assert distributed.shape == single.shape
    # The same operations in two processes: equal to the last few bits (numpy's vector
    # kernels may round a reduction differently with the data's alignment in memory).
    np.testing.assert_allclose(distributed, single, rtol=0, atol=1e-12)
