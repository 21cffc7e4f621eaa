"""The collision filter's moving shapes: each robot link a capsule between successive joint
origins, the cabin a box and the pilot a sphere, grown by a clearance, with their FCL
broad-phase manager (:mod:`robot.model.collision`)."""

from __future__ import annotations

import math

import fcl
import numpy as np


def segment_pose(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Rotation taking z onto a→b, the midpoint, the length (scalar arithmetic: np.cross
    costs tens of microseconds on 3-vectors)."""
    ax, ay, az = (b - a).tolist()
    length = math.sqrt(ax * ax + ay * ay + az * az)
    if length < 1e-9:
        return np.eye(3), (a + b) / 2, length
    zx, zy, zz = ax / length, ay / length, az / length
    # x = helper × z with helper = e_x (or e_y when z is near e_x), normalised; y = z × x.
    if abs(zx) < 0.9:
        xx, xy, xz = 0.0, -zz, zy
    else:
        xx, xy, xz = zz, 0.0, -zx
    n = math.sqrt(xx * xx + xy * xy + xz * xz)
    xx, xy, xz = xx / n, xy / n, xz / n
    yx, yy, yz = zy * xz - zz * xy, zz * xx - zx * xz, zx * xy - zy * xx
    rotation = np.array(((xx, yx, zx), (xy, yy, zy), (xz, yz, zz)))
    return rotation, (a + b) / 2, length


def pairs(first, second):
    """Two sequences of one length side by side (a length mismatch is a bug: it raises)."""
    return zip(first, second, strict=True)  # pragma: no mutate (strict= only asserts)


class MovingSet:
    """The moving objects (links, cabin, pilot) grown by ``grow`` [m], with their manager."""

    def __init__(self, radii, lengths, cabin_size, pilot_radius, grow: float):
        self.link_shapes = [fcl.Capsule(r + grow, length) for r, length in pairs(radii, lengths)]
        self.cabin_shape = fcl.Box(*(v + 2 * grow for v in cabin_size))
        self.pilot_shape = fcl.Sphere(pilot_radius + grow)
        # Placed at the identity until :meth:`place`.
        self.links = [fcl.CollisionObject(s) for s in self.link_shapes]
        self.cabin = fcl.CollisionObject(self.cabin_shape)
        # The cabin at its true size, for the cabin against the grown links (one side grown).
        self.cabin_core = fcl.CollisionObject(fcl.Box(*cabin_size))
        self.pilot = fcl.CollisionObject(self.pilot_shape)
        # The base is queried on its own: it is not checked against what it stands on.
        self.base = self.links[0]
        self.manager = fcl.DynamicAABBTreeCollisionManager()
        self.manager.registerObjects([*self.links[1:], self.cabin, self.pilot])
        self.manager.setup()

    def place(self, link_tfs, cabin_tf, pilot_tf) -> None:
        for obj, tf in pairs(self.links, link_tfs):
            obj.setTransform(tf)
        self.cabin.setTransform(cabin_tf)
        self.cabin_core.setTransform(cabin_tf)
        self.pilot.setTransform(pilot_tf)
        self.manager.update()
