"""The collision filter (python-fcl): no configuration that collides, or comes inside the
safety margin, is passed on.

Moving objects: the robot's links as capsules between successive joint origins (base from
0.5 m above the base plate up to joint 2, upper arm, elbow, forearm, wrist to the flange),
the cabin as a box and the pilot as a sphere at the head point. They are checked against the
fixed scene (floor, track, second robot, controller cabinets, wall) through FCL's broad-phase
manager, and the cabin against the robot's links other than the wrist it is mounted on.
Transforms are updated in place each frame.

:meth:`CollisionFilter.filter` takes a candidate configuration and returns one that is safe:
the candidate itself, or the furthest point toward it from the last safe configuration
(found by bisection), recording an event with the pair of objects and the distance.
"""

from __future__ import annotations

from dataclasses import dataclass

import fcl
import numpy as np
import pinocchio as pin

from robot.model import RobotModel

_LINKS = ("base", "upper-arm", "elbow", "forearm", "wrist")


@dataclass(frozen=True, slots=True)
class Clearance:
    """The closest pair at a configuration: distance [m] (negative or zero: in contact) and
    the two object names."""

    distance: float
    pair: tuple[str, str]


@dataclass(frozen=True, slots=True)
class CollisionEvent:
    """A candidate configuration the filter refused. distance [m] of the closest pair;
    fraction of the step toward the candidate that was kept (0: held)."""

    pair: tuple[str, str]
    distance: float
    fraction: float


def _transform(rotation: np.ndarray, translation: np.ndarray) -> fcl.Transform:
    return fcl.Transform(rotation, translation)


def _segment_pose(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Rotation taking z onto a→b, the midpoint, the length."""
    axis = b - a
    length = float(np.linalg.norm(axis))
    z = axis / length if length > 1e-9 else np.array((0.0, 0.0, 1.0))
    helper = np.array((1.0, 0.0, 0.0)) if abs(z[0]) < 0.9 else np.array((0.0, 1.0, 0.0))
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.column_stack([x, y, z]), (a + b) / 2, length


class CollisionFilter:
    """Collision checks of ``model``'s robot, cabin and pilot against its cell's scene."""

    def __init__(self, model: RobotModel, bisection_steps: int = 5):
        self.model = model
        geometry = model.cell.collision
        self.margin = geometry.margin
        self.bisection_steps = bisection_steps
        self._radii = geometry.link_radii
        self._names: dict[int, str] = {}
        self._scene = fcl.DynamicAABBTreeCollisionManager()
        scene_objects = []
        # FCL reports the geometries of the closest pair; names are kept by geometry (the
        # geometries are held here, so their ids stay valid).
        self._geometries: list[object] = []
        for obstacle in geometry.obstacles:
            shape = fcl.Box(*obstacle.size)
            scene_objects.append(fcl.CollisionObject(
                shape, _transform(np.eye(3), np.array(obstacle.center))))
            self._name(shape, obstacle.name)
        self._scene.registerObjects(scene_objects)
        self._scene.setup()
        # Capsules are rebuilt only when their length changes (the elbow offset is rigid:
        # every segment has a fixed length, so this happens once).
        self._links: list[fcl.CollisionObject] = []
        self._link_shapes: list[object] = []
        cabin_shape, pilot_shape = fcl.Box(*geometry.cabin_size), fcl.Sphere(geometry.pilot_radius)
        self._cabin = fcl.CollisionObject(cabin_shape, fcl.Transform())
        self._pilot = fcl.CollisionObject(pilot_shape, fcl.Transform())
        self._cabin_center = np.array(geometry.cabin_center)
        self._name(cabin_shape, "cabin")
        self._name(pilot_shape, "pilot")
        self._moving = fcl.DynamicAABBTreeCollisionManager()
        self._last_safe: np.ndarray | None = None
        self.events: list[CollisionEvent] = []
        self._place(model.cell.neutral)
        self._moving.registerObjects([*self._links, self._cabin, self._pilot])
        self._moving.setup()

    def _segments(self, q: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        m, d = self.model.model, self.model.data
        pin.framesForwardKinematics(m, d, q)
        joints = [d.oMi[m.getJointId(f"joint_{k}")].translation.copy() for k in range(1, 7)]
        base_axis = d.oMi[m.getJointId("joint_1")].rotation[:, 2]
        flange = d.oMf[self.model.frame_ids["flange"]].translation.copy()
        base_low = joints[0] + 0.5 * base_axis
        return [(base_low, joints[1]), (joints[1], joints[2]), (joints[2], joints[3]),
                (joints[3], joints[4]), (joints[4], flange)]

    def _place(self, q: np.ndarray) -> None:
        q = np.asarray(q, dtype=float)
        segments = self._segments(q)
        if not self._links:
            for (a, b), radius, name in zip(segments, self._radii, _LINKS, strict=True):
                _, _, length = _segment_pose(a, b)
                shape = fcl.Capsule(radius, max(length, 1e-3))
                self._links.append(fcl.CollisionObject(shape, fcl.Transform()))
                self._link_shapes.append(shape)
                self._name(shape, name)
        for obj, (a, b) in zip(self._links, segments, strict=True):
            rotation, middle, _ = _segment_pose(a, b)
            obj.setTransform(_transform(rotation, middle))
        cabin = self.model.data.oMf[self.model.frame_ids["cabin"]]
        self._cabin.setTransform(_transform(cabin.rotation, cabin.act(self._cabin_center)))
        head = self.model.data.oMf[self.model.frame_ids["head"]]
        self._pilot.setTransform(_transform(np.eye(3), head.translation.copy()))

    def clearance(self, q: np.ndarray) -> Clearance:
        """The closest pair at configuration q."""
        self._place(q)
        self._moving.update()
        data = fcl.DistanceData(request=fcl.DistanceRequest(enable_nearest_points=False))
        self._scene.distance(self._moving, data, fcl.defaultDistanceCallback)
        best = Clearance(data.result.min_distance, self._pair(data.result))
        # The cabin against the robot's own links (not the wrist it is mounted on).
        for link, shape in zip(self._links[:-1], self._link_shapes[:-1], strict=True):
            distance = fcl.distance(self._cabin, link, fcl.DistanceRequest(), fcl.DistanceResult())
            if distance < best.distance:
                best = Clearance(distance, ("cabin", self._names[id(shape)]))
        return best

    def _name(self, shape: object, name: str) -> None:
        self._geometries.append(shape)
        self._names[id(shape)] = name

    def _pair(self, result: fcl.DistanceResult) -> tuple[str, str]:
        return (self._names.get(id(result.o1), "?"), self._names.get(id(result.o2), "?"))

    def safe(self, q: np.ndarray) -> bool:
        return self.clearance(q).distance >= self.margin

    def reset(self, q: np.ndarray) -> None:
        """Starts from a configuration known to be safe (the neutral pose, typically)."""
        self._last_safe = np.array(q, dtype=float)
        self.events.clear()

    def filter(self, candidate: np.ndarray) -> np.ndarray:
        """A safe configuration: ``candidate`` if it keeps the margin, else the furthest
        point toward it from the last safe configuration (an event is recorded)."""
        candidate = np.asarray(candidate, dtype=float)
        if self._last_safe is None:
            raise RuntimeError("CollisionFilter.filter before reset")
        if np.isfinite(candidate).all():
            clearance = self.clearance(candidate)
            if clearance.distance >= self.margin:
                self._last_safe = candidate.copy()
                return candidate
        else:
            clearance = Clearance(float("nan"), ("input", "non-finite"))
            candidate = self._last_safe
        lo, hi = 0.0, 1.0
        start = self._last_safe
        for _ in range(self.bisection_steps):
            mid = (lo + hi) / 2
            if self.safe(start + mid * (candidate - start)):
                lo = mid
            else:
                hi = mid
        result = start + lo * (candidate - start)
        self.events.append(CollisionEvent(clearance.pair, clearance.distance, lo))
        self._last_safe = result.copy()
        return result
