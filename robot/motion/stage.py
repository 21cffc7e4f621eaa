"""The robot motion stage: a head cue in, joint setpoints for the controller out.

Per 60 Hz frame: the desired head pose (the neutral head pose moved by the cue), inverse
kinematics warm-started from the previous frame, the collision filter, then the trajectory
limiter on the controller grid. Each layer guarantees its part of the safety chain (see
docs/explanation/architecture.md): the IK stays inside the working limits, the filter passes nothing inside
the margin, Ruckig keeps speed, acceleration and jerk and every axis able to stop before its
limit. Events of every layer are collected here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aircraft.flight_model import FRAME_DT
from robot.joint_command import JointCommand
from robot.model.clearance_anchor import ClearanceAnchor, chain_levers
from robot.model.clearance_guard import ClearanceGuard
from robot.model.collision import CollisionFilter
from robot.model.kinematics import RobotModel
from robot.model.limit_guard import LimitGuard
from robot.motion.ik import HeadIK
from robot.motion.trajectory import TrajectoryLimiter


@dataclass(frozen=True, slots=True)
class MotionEvent:
    """Something a robot layer did on its own: t [s], layer ('ik', 'collision', 'target': a
    joint target not finite or outside the working limits), message."""

    t: float
    layer: str
    message: str


@dataclass(frozen=True, slots=True)
class MotionFrame:
    """The stage's result for one frame: the configuration passed to the limiter (after IK
    and collision filter) and the controller setpoints."""

    target: np.ndarray
    command: JointCommand
    reached: bool


class RobotMotionStage:
    """Head cues to joint commands for the cell of ``model``."""

    PREDICTION_CLEARANCE = 0.05
    """Extra clearance [m] the predicted end of a frame and its braking point must keep, for
    the path between the checked points."""

    def __init__(self, model: RobotModel, cycle: float | None = None, frame: float = FRAME_DT):
        self.model = model
        self.ik = HeadIK(model)
        self.collision = CollisionFilter(model, clearances=(self.PREDICTION_CLEARANCE,))
        self.limiter = (TrajectoryLimiter(model.cell, frame=frame) if cycle is None
                        else TrajectoryLimiter(model.cell, cycle, frame))
        self.neutral_head = model.pose(model.cell.neutral, "head")
        self.levers = chain_levers(model)
        # Spares most frames their collision queries (see robot/model/clearance_anchor.py).
        self.anchor = ClearanceAnchor(self.collision, self.levers)
        # The bridge's own check of every reference (the step from the last one and the
        # stop the robot could still make from it): a frame is sent only if it passes, so
        # that the chain and the link agree on what is clear.
        self.link_check = ClearanceGuard(model, LimitGuard(model.cell, self.limiter.cycle))
        self.events: list[MotionEvent] = []
        self.reset()

    def reset(self, q: np.ndarray | None = None) -> None:
        """Starts at rest at q (the neutral pose by default; a new stage starts there)."""
        self._q = np.array(self.model.cell.neutral if q is None else q, dtype=float)
        self.collision.reset(self._q)
        self.limiter.reset(self._q)
        self.events.clear()
        self.anchor.clear()
        self._unreached = False

    def head_target(self, position: np.ndarray, rotation: np.ndarray) -> np.ndarray:
        """4×4 head pose for a cue: displacement [m] and orientation relative to neutral,
        both in the cell frame."""
        target = np.eye(4)
        target[:3, :3] = rotation @ self.neutral_head[:3, :3]
        target[:3, 3] = self.neutral_head[:3, 3] + position
        return target

    def step(self, t: float, position: np.ndarray, rotation: np.ndarray) -> MotionFrame:
        """One frame at time t [s] for a head displacement and orientation (see
        :meth:`head_target`); non-finite input holds the previous configuration."""
        target = self.head_target(np.asarray(position, float), np.asarray(rotation, float))
        result = self.ik.solve(target, self._q)
        if not result.reached and not self._unreached:
            self.events.append(MotionEvent(t, "ik", (
                f"t={t:.3f} s: head pose not reachable; closest {result.position_error_mm:.3f} mm, "
                f"{result.rotation_error_deg:.4f}° away")))
        self._unreached = not result.reached
        return self.step_joints(t, result.q, result.reached)

    @property
    def target(self) -> np.ndarray:
        """The last frame's accepted configuration (7,) [m, rad]: the target passed to the
        limiter, or where the axes are after a frame that braked."""
        return self._q

    def step_joints(self, t: float, q: np.ndarray, reached: bool = True) -> MotionFrame:
        """One frame at time t [s] toward the target configuration q (7,) [m, rad], inside
        the working limits (the IK's solution, or a joint-space cueing's target): the
        collision filter, then the trajectory limiter; ``reached`` is reported as given."""
        q = np.asarray(q, float)
        cell = self.model.cell
        if not np.isfinite(q).all() or np.any(q < cell.lower) or np.any(q > cell.upper):
            self.events.append(MotionEvent(t, "target", (
                f"t={t:.3f} s: target configuration not finite or outside the working limits; "
                "clamped (holding where not finite)")))
            q = np.clip(np.where(np.isfinite(q), q, self._q), cell.lower, cell.upper)
        extra = self.PREDICTION_CLEARANCE
        # The setpoints lag and may overshoot the target: a frame is accepted only if
        # everything it touches keeps the margin with the prediction clearance to spare: where
        # it starts, each setpoint, where the axes would come to rest braking from its end,
        # and the target itself. Most frames are vouched for by the clearance anchor alone.
        snapshot = self.limiter.snapshot()
        start, start_v = np.array(snapshot[0]), np.array(snapshot[1])
        command = self.limiter.step(q)
        stop = self.limiter.stop_point()
        # The bridge's guard judges each setpoint with the stop it commits the robot to: a box
        # that holds them all, certified with the prediction clearance, holds each of its
        # (smaller) boxes with the margin, so one certificate vouches for both.
        touched = np.vstack((start, command.positions, stop, q,
                             self._link_stops(start_v, command)))
        if self.anchor.cover(touched, extra):
            safe = q
            self.collision.accept(safe)
            verified = True
        else:
            # Near an obstacle: the collision filter scales the step back, and the frame is
            # planned again toward what it passes.
            self.limiter.restore(snapshot)
            n_events = len(self.collision.events)
            safe = self.collision.filter(q)
            for event in self.collision.events[n_events:]:
                self.events.append(MotionEvent(t, "collision", (
                    f"t={t:.3f} s: {event.pair[0]} and {event.pair[1]} at "
                    f"{event.distance:.3f} m; kept {event.fraction:.2f} of the step")))
            command = self.limiter.step(safe)
            end, stop = command.positions[-1], self.limiter.stop_point()
            verified = (((self.collision.safe(end, extra) and self.collision.safe(stop, extra))
                         or self._path_keeps_margin(start, command.positions, stop))
                        and self._link_passes(start, start_v, command,
                                              self._link_stops(start_v, command)))
        if not verified:
            # Otherwise the axes brake toward where they are, a stop the previous frame verified.
            self.limiter.restore(snapshot)
            command = self.limiter.hold()
            safe = command.positions[-1].copy()
            if self.collision.safe(safe):
                self.collision.accept(safe)
            self.events.append(MotionEvent(t, "collision", (
                f"t={t:.3f} s: the planned motion would not keep the margin; braking")))
        self._q = safe
        return MotionFrame(safe, command, reached)

    def _link_stops(self, start_velocity: np.ndarray, command: JointCommand) -> np.ndarray:
        """Where the bridge's guard reckons each setpoint of ``command`` would let the robot
        come to rest (its braking from the setpoint's speed and the last cycle's change)."""
        previous = np.vstack((start_velocity, command.velocities[:-1]))
        return command.positions + self.link_check.limits.braking_travels(command.velocities,
                                                                          previous)

    def _link_passes(self, start: np.ndarray, start_velocity: np.ndarray,
                     command: JointCommand, stops: np.ndarray) -> bool:
        """Whether the bridge's clearance check passes every setpoint of ``command`` in turn,
        from the limiter's state at the frame's start (position [m, rad], velocity), with
        ``stops`` (:meth:`_link_stops`)."""
        position, velocity = start, start_velocity
        for p, v, stop in zip(command.positions, command.velocities, stops, strict=True):
            if self.link_check.check(p, v, position, velocity, stop) is not None:
                return False
            position, velocity = p, v
        return True

    def _path_keeps_margin(self, start: np.ndarray, setpoints: np.ndarray,
                           stop: np.ndarray) -> bool:
        """Near an obstacle (inside the prediction clearance: braked there, or started
        there) a frame must still be able to move, away above all: it passes when the whole
        path keeps the margin, each step from its start through its setpoints to its braking
        point certified by a clearance anchor at the step's centre (the chain levers bound
        every configuration in the box between the step's ends)."""
        points = np.vstack((start, setpoints, stop))
        return all(self.anchor.cover(points[k:k + 2]) for k in range(len(points) - 1))
