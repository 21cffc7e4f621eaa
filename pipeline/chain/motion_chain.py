"""The motion chain of one 60 Hz frame in one process: an aircraft sample in, the robot's
setpoints out (and handed to a publisher), with what each stage cost.

Stages, in order (docs/explanation/architecture.md): ``flight`` (the flight model's frame, measured
by the caller), ``cueing`` (conditioning, scaling, washout, tilt coordination, vestibular
models: :class:`pipeline.cueing.stage.CueingStage`; or the joint-space MPC,
:class:`pipeline.mpc.stage.MpcCueingStage`), ``robot`` (IK, collision filter,
Ruckig: :class:`robot.motion.stage.RobotMotionStage`; without the IK after the MPC, which
plans the axes itself) and ``publish`` (the joint command encoded and put on Zenoh, when a
publisher is given).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

from aircraft.sample import AircraftSample
from pipeline.cueing.head_cue import HeadCue
from pipeline.cueing.stage import CueingStage
from pipeline.mpc.stage import MpcCueingStage
from robot.joint_command import JointCommand
from robot.motion.stage import MotionFrame, RobotMotionStage

STAGES = ("flight", "cueing", "robot", "publish")


@dataclass(frozen=True, slots=True)
class ChainFrame:
    """One frame through the chain; costs [s] per stage in the order of :data:`STAGES`."""

    sample: AircraftSample
    cue: HeadCue
    motion: MotionFrame
    costs: tuple[float, float, float, float]

    @property
    def total(self) -> float:
        """From the flight model's frame to the command published [s]."""
        return sum(self.costs)


class MotionChain:
    """cueing → robot motion → publish, frame by frame."""

    def __init__(self, cueing: CueingStage | MpcCueingStage, robot: RobotMotionStage,
                 publish: Callable[[JointCommand], None] | None = None,
                 clock: Callable[[], float] = time.perf_counter):
        self.cueing = cueing
        self.robot = robot
        self.publish = publish
        self._clock = clock
        self._started = False

    def reset(self, first: AircraftSample) -> None:
        """Starts the filters in the steady state of ``first`` and the robot at neutral."""
        self.cueing.reset(first)
        self.robot.reset()
        self._started = True

    def resume(self, sample: AircraftSample) -> None:
        """Starts the cueing again on ``sample`` from where the robot stage left the axes
        (after a pause in which the robot stage alone took the head back to neutral)."""
        if self.cueing.plans_joints:
            self.cueing.reset(sample, self.robot.target)
        else:
            self.cueing.reset(sample)

    def step(self, sample: AircraftSample, flight_cost: float = 0.0) -> ChainFrame:
        """The frame for ``sample``; ``flight_cost`` [s] is what producing it cost."""
        if not self._started:
            self.reset(sample)
        clock = self._clock
        start = clock()
        cue = self.cueing.step(sample)
        cued = clock()
        if self.cueing.plans_joints:
            motion = self.robot.step_joints(sample.t, self.cueing.joint_target)
            command = motion.command
            self.cueing.adopt(motion.target, command.velocities[-1], command.accelerations[-1])
        else:
            motion = self.robot.step(sample.t, cue.position, cue.rotation())
        return self._published(sample, cue, motion, (flight_cost, cued - start), cued)

    def hold(self, sample: AircraftSample, cue: HeadCue) -> ChainFrame:
        """The frame for ``sample`` with ``cue`` given instead of cued (a paused flight's
        neutral head): the robot stage and the publisher only, no cueing cost."""
        start = self._clock()
        motion = self.robot.step(sample.t, cue.position, cue.rotation())
        return self._published(sample, cue, motion, (0.0, 0.0), start)

    def _published(self, sample: AircraftSample, cue: HeadCue, motion: MotionFrame,
                   before: tuple[float, float], robot_start: float) -> ChainFrame:
        """``motion`` handed to the publisher, the frame with the robot stage's cost (from
        ``robot_start``) and the publisher's after the flight's and cueing's ``before``."""
        clock = self._clock
        moved = clock()
        if self.publish is not None:
            self.publish(motion.command)
        return ChainFrame(sample, cue, motion, (*before, moved - robot_start, clock() - moved))


def observer_events(on_frame) -> list[tuple[float, str, str]]:
    """What an ``on_frame`` observer of a flight has to record (t [s], kind, message), if it
    says (its ``events()``: the 3-D view's process gone, say); none otherwise."""
    events = getattr(on_frame, "events", None)
    return list(events()) if callable(events) else []
