"""A configuration whose clearances were measured, certifying the configurations near it.

The robot motion stage needs every configuration it passes on, and every point the
setpoints of a frame reach, to keep the safety margin. A collision query per point costs
tens of microseconds; a smooth motion moves the robot by a centimetre or two a frame. So the
stage measures the distances once at an anchor configuration and bounds how much any later
configuration can have eaten into them:

- against the scene, no point of the robot, cabin or pilot moves further than
  Σ |Δq_i| · lever_i (the chain levers, an upper bound valid in every configuration);
- between the cabin and a robot link, only the axes after the joint that carries the link
  change their relative pose, so only those terms count.

A configuration is certified when, for every pair, the distance at the anchor less that
bound still leaves the margin plus the clearance asked for. Only when the motion has used up
the room is a new anchor measured.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from robot.model.collision import CollisionFilter
from robot.model.kinematics import RobotModel


def chain_levers(model: RobotModel) -> np.ndarray:
    """Per axis, an upper bound on how far any point of the robot, cabin or pilot moves per
    unit of that axis: 1 per metre of track; per radian of joint i, the length of the chain
    from joint i's origin to the flange, plus the farthest point of the cabin or pilot from the
    flange, plus the largest capsule radius. By the triangle inequality it holds in every
    configuration."""
    cell = model.cell
    geometry = cell.collision
    links = [math.hypot(row.a, row.d) for row in cell.dh]
    rotation, offset = cell.mount[:3, :3], cell.mount[:3, 3]
    half, center = np.array(geometry.cabin_size) / 2, np.array(geometry.cabin_center)
    corners = [offset + rotation @ (center + half * np.array(signs))
               for signs in itertools.product((-1.0, 1.0), repeat=3)]
    head = offset + rotation @ cell.head
    cabin_reach = max(max(float(np.linalg.norm(c)) for c in corners),
                      float(np.linalg.norm(head)) + geometry.pilot_radius)
    radius = max(geometry.link_radii)
    levers = np.ones(7)
    for joint in range(6):
        levers[joint + 1] = sum(links[joint:]) + cabin_reach + radius
    return levers


class ClearanceAnchor:
    """Certifies configurations near a measured one for ``collision``'s cell; levers: per
    axis, the chain lever [m per m of track, m per rad of joint]."""


    def __init__(self, collision: CollisionFilter, levers: np.ndarray):
        self.collision = collision
        axes = np.arange(len(levers))
        # Row 0: the scene pairs (every axis counts); then one row per cabin-link pair.
        self._levers = np.array([levers, *(np.where(axes > carrier, levers, 0.0)
                                           for carrier in CollisionFilter.SELF_CARRIERS)])
        self.q: np.ndarray | None = None
        self._room = np.zeros(len(self._levers))
        self.measurements = 0

    def clear(self) -> None:
        """Forgets the anchor (after a reset, or when the cell changed)."""
        self.q = None

    def measure(self, q: np.ndarray) -> None:
        """Makes q the anchor: one distance query per pair."""
        distances = self.collision.pair_distances(q)
        self._room = distances - self.collision.margin - self.collision.DISTANCE_TOLERANCE
        self.q = np.array(q, dtype=float)
        self.measurements += 1

    def cover(self, configurations: np.ndarray, extra: float = 0.0) -> bool:
        """True when every configuration in the per-axis box around ``configurations`` (n×7)
        keeps the margin plus ``extra`` [m]: with the current anchor if it can vouch for them,
        else with a new anchor measured at the box's centre (where the bound is tightest)."""
        lower, upper = configurations.min(axis=0), configurations.max(axis=0)
        if self.q is not None:
            deviation = np.maximum(upper - self.q, self.q - lower)
            if self.certifies(deviation, extra):
                return True
        self.measure((lower + upper) / 2)
        return self.certifies((upper - lower) / 2, extra)

    def certifies(self, deviation: np.ndarray, extra: float = 0.0) -> bool:
        """True when every configuration whose axes are within ``deviation`` (per axis,
        absolute) of the anchor's keeps the margin plus ``extra`` [m] from everything."""
        if self.q is None:
            return False
        return bool((self._levers @ deviation < self._room - extra).all())
