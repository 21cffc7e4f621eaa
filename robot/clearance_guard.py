"""The bridge's own collision check on every outgoing reference, independent of the robot
motion stage (the last layer before the controller, beside the limit guard).

A joint-command stream that keeps every limit can still put the cabin into the track: a
publisher other than the motion stage, or a motion stage with a wrong cell. So each
reference must keep the cell's collision margin, and so must the point where the axes
would come to rest braking from it at full deceleration (the stop the bridge can still
make), and the point halfway between. Most cycles are vouched for by a clearance anchor
(one distance query per pair at an anchor configuration, the chain levers bounding what a
motion can have used of it); near an obstacle each point gets its own collision query.

A reference inside the margin passes only when it does not come closer than the last
reference did: a robot that is already too close (started there, or pushed there) may
still move away, and may hold where it is.
"""

from __future__ import annotations

import numpy as np

from robot.clearance_anchor import ClearanceAnchor, chain_levers
from robot.collision import CollisionFilter
from robot.limit_guard import LimitGuard
from robot.model import RobotModel


class ClearanceGuard:
    """Checks references for ``model``'s cell; ``limits`` gives the braking distances."""

    def __init__(self, model: RobotModel, limits: LimitGuard):
        self.collision = CollisionFilter(model)
        self.anchor = ClearanceAnchor(self.collision, chain_levers(model))
        self.limits = limits
        self.margin = self.collision.margin

    def stop_point(self, position: np.ndarray, velocity: np.ndarray,
                   previous_velocity: np.ndarray) -> np.ndarray:
        """Where each axis comes to rest braking time-optimally from this reference (position
        [m, rad], velocity, the previous cycle's velocity for the acceleration)."""
        return position + np.sign(velocity) * self.limits.braking_travel(velocity,
                                                                         previous_velocity)

    def check(self, position: np.ndarray, velocity: np.ndarray, previous_position: np.ndarray,
              previous_velocity: np.ndarray) -> str | None:
        """None when the reference keeps the margin (or comes no closer than the last one),
        else why not (one line, naming the pair and the distance)."""
        stop = self.stop_point(position, velocity, previous_velocity)
        if not np.isfinite(stop).all():
            return "non-finite reference"
        if self.anchor.cover(np.vstack((previous_position, position, stop))):
            return None
        points = (position, 0.5 * (position + stop), stop)
        if all(self.collision.safe(q) for q in points):
            return None
        closest = min((self.collision.clearance(q) for q in points), key=lambda c: c.distance)
        before = self.collision.clearance(previous_position)
        if closest.distance >= before.distance:
            return None
        where = "the reference" if not self.collision.safe(position) else "its braking path"
        return (f"{where} would come inside the {self.margin:.3f} m margin (closest: "
                f"{closest.pair[0]} and {closest.pair[1]}, {closest.distance:.3f} m)")
