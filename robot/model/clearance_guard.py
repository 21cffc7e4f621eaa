"""The bridge's own collision check on every outgoing reference (the last layer before the
controller, beside the limit guard), kept beside the cell's model so that the robot motion
stage can plan against it: the stage sends a frame only if every setpoint would pass.

A joint-command stream that keeps every limit can still put the cabin into the track: a
publisher other than the motion stage, or a motion stage with a wrong cell. So the motion of
each reference must keep the cell's collision margin: the step from the last reference and
the stop the bridge can still make from it, braking every axis at full deceleration. A
clearance anchor (one distance query per pair at a box's centre, the chain levers bounding
every configuration in the box) certifies the per-axis box around the previous reference,
the reference and its braking point, which holds the whole path whatever each axis does.
Where that box is too large for the room left, the braking path itself is followed: the
stop as Ruckig plans it (each axis on its own schedule), sampled at ``BRAKING_SAMPLES``
instants (by default), each piece between two samples certified by its own box (each axis moves one way
only between them). A reference whose path cannot be certified is refused, and the robot
brakes along the last certified one.

A robot already inside the margin (started there, or pushed there) may still move away: a
reference passes when, at it and at its braking point, no pair inside the margin is closer
than at the last reference, and nothing is in contact.
"""

from __future__ import annotations

import numpy as np
from ruckig import ControlInterface, InputParameter, Result, Ruckig, Synchronization, Trajectory

from robot.model.clearance_anchor import ClearanceAnchor, chain_levers
from robot.model.collision import CollisionFilter
from robot.model.kinematics import RobotModel
from robot.model.limit_guard import LimitGuard

BRAKING_SAMPLES = 8
"""Instants at which a braking path too long for one box is followed (from the reference to
rest)."""


class ClearanceGuard:
    """Checks references for ``model``'s cell; ``limits`` gives the braking distances;
    ``samples``: the instants at which a braking path is followed (BRAKING_SAMPLES)."""

    def __init__(self, model: RobotModel, limits: LimitGuard, samples: int = BRAKING_SAMPLES):
        self.samples = samples
        self.collision = CollisionFilter(model)
        self.anchor = ClearanceAnchor(self.collision, chain_levers(model))
        self.limits = limits
        self.margin = self.collision.margin
        axes = len(limits.a_max)
        self._otg, self._stop, self._trajectory = Ruckig(axes), InputParameter(axes), Trajectory(axes)
        self._stop.control_interface = ControlInterface.Velocity
        self._stop.synchronization = Synchronization.No
        self._stop.max_velocity = (limits.v_max * 10).tolist()  # a stop is never speed-bound
        self._stop.max_acceleration = limits.a_max.tolist()
        self._stop.max_jerk = limits.j_max.tolist()
        self._stop.target_velocity = [0.0] * axes
        self._stop.target_acceleration = [0.0] * axes

    def braking_path(self, position: np.ndarray, velocity: np.ndarray,
                     previous_velocity: np.ndarray) -> np.ndarray | None:
        """The configurations a time-optimal stop from this reference passes through, at
        ``samples`` + 1 instants from the reference to rest (None if no stop could be
        planned)."""
        acceleration = (velocity - previous_velocity) / self.limits.cycle
        stop = self._stop
        stop.current_position = position.tolist()
        stop.current_velocity = velocity.tolist()
        stop.current_acceleration = np.clip(acceleration, -self.limits.a_max,
                                            self.limits.a_max).tolist()
        try:
            result = self._otg.calculate(stop, self._trajectory)
        except Exception:  # ruckig.RuckigError derives from Exception alone
            return None
        if result not in (Result.Working, Result.Finished):
            return None
        duration = self._trajectory.duration
        return np.array([self._trajectory.at_time(duration * k / self.samples)[0]
                         for k in range(self.samples + 1)])

    def stop_point(self, position: np.ndarray, velocity: np.ndarray,
                   previous_velocity: np.ndarray) -> np.ndarray:
        """Where each axis comes to rest braking time-optimally from this reference (position
        [m, rad], velocity, the previous cycle's velocity for the acceleration)."""
        return position + self.limits.braking_travel(velocity, previous_velocity)

    def check(self, position: np.ndarray, velocity: np.ndarray, previous_position: np.ndarray,
              previous_velocity: np.ndarray, stop: np.ndarray | None = None) -> str | None:
        """None when the step from the previous reference and the braking from this one keep
        the margin (or, inside it already, come no closer), else why not (one line, naming
        the closest pair and its distance [m]). ``stop``: the reference's :meth:`stop_point`
        when the caller has it already."""
        if stop is None:
            stop = self.stop_point(position, velocity, previous_velocity)
        if not np.isfinite(stop).all():
            return "non-finite reference"
        if self.anchor.cover(np.vstack((previous_position, position, stop))):
            return None
        path = self.braking_path(position, velocity, previous_velocity)
        if path is not None:
            path = np.vstack((previous_position, path))
            if all(self.anchor.cover(path[k:k + 2]) for k in range(len(path) - 1)):
                return None
        before = self.collision.pair_distances(previous_position)
        inside = self.margin + self.collision.DISTANCE_TOLERANCE
        if (before >= inside).all():
            return self._refusal("its braking path is not certified clear", position, stop)
        for q in (position, stop):
            pairs = self.collision.pair_distances(q)
            if (pairs < 0).any() or ((pairs < inside) & (pairs < before)).any():
                return self._refusal("inside the margin, it would come closer", position, stop)
        return None

    def _refusal(self, why: str, position: np.ndarray, stop: np.ndarray) -> str:
        closest = min((self.collision.clearance(q) for q in (position, stop)),
                      key=lambda c: c.distance)
        return (f"{why} (margin {self.margin:.3f} m; closest at the reference or its braking "
                f"point: {closest.pair[0]} and {closest.pair[1]}, {closest.distance:.3f} m)")
