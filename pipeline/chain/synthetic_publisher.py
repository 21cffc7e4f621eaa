"""A joint-command publisher for bring-up and soak tests: a synthetic head motion through the
robot motion stage (IK, collision filter, Ruckig), published at 60 Hz in real time.

The motion is a sum of slow sinusoids around the neutral pose (surge, sway, heave, roll,
pitch, yaw), ramped in over the first seconds so the robot starts from rest; ``amplitude``
scales it (1: about a third of the reachable head envelope).
"""

from __future__ import annotations

import math
import threading

import numpy as np

from aircraft.attitude import rotation as zyx_rotation
from aircraft.flight_model import FRAME_DT
from aircraft.frame_clock import FrameClock
from robot.cell import Cell
from robot.link.command_publisher import JointCommandPublisher
from robot.link.config import LinkConfig
from robot.link.zenoh_session import Keys, close_session, open_session
from robot.model.kinematics import RobotModel
from robot.motion.stage import RobotMotionStage

RAMP = 2.0
"""Seconds over which the synthetic motion ramps in from rest [s]."""


def synthetic_head(t: float, amplitude: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Head displacement [m] and rotation at time t [s] of the synthetic motion."""
    ramp = min(1.0, t / RAMP) ** 2 * amplitude
    position = ramp * np.array((0.25 * math.sin(0.5 * t), 0.08 * math.sin(0.7 * t + 1.0),
                                0.12 * math.sin(0.9 * t)))
    rotation = zyx_rotation(ramp * math.radians(6) * math.sin(0.4 * t + 0.5),
                          ramp * math.radians(8) * math.sin(0.3 * t),
                          ramp * math.radians(5) * math.sin(0.25 * t + 2.0))
    return position, rotation


def publish_synthetic(config: LinkConfig, cell: Cell, stop: threading.Event,
                      seconds: float | None = None, amplitude: float = 1.0) -> int:
    """Publishes until ``stop`` is set or ``seconds`` have passed; returns the frames sent."""
    stage = RobotMotionStage(RobotModel(cell))
    stage.reset()
    session = open_session(config)
    publisher = JointCommandPublisher(session, Keys.of(config), "publish-joints")
    clock = FrameClock(FRAME_DT, realtime=True)
    frames = 0
    try:
        while not stop.is_set() and (seconds is None or frames * FRAME_DT < seconds):
            clock.wait()
            position, rotation = synthetic_head(frames * FRAME_DT, amplitude)
            frame = stage.step(frames * FRAME_DT, position, rotation)
            publisher.put(frame.command)
            frames += 1
    finally:
        close_session(session, (publisher,))
    return frames


def start_synthetic(link, seconds: float | None = None, amplitude: float = 1.0) -> None:
    """``robocue publish-joints`` as the command publisher of ``link`` (a
    :class:`robot.link.launcher.LinkProcesses`), for ``seconds`` (None: until stopped) at
    ``amplitude``."""
    args = ["publish-joints", "--amplitude", str(amplitude)]
    if seconds is not None:
        args += ["--seconds", str(seconds)]
    link.start_publisher("pipeline.cli", args)
