"""The collision filter (python-fcl): no configuration that collides, or comes inside the
safety margin, is passed on.

Moving objects: the robot's links as capsules between successive joint origins (base from
0.5 m above the base plate up to joint 2, upper arm, elbow, forearm, wrist to the flange),
the cabin as a box and the pilot as a sphere at the head point. They are checked against the
fixed scene (floor, track, second robot, controller cabinets, wall) through FCL's broad-phase
manager, and the cabin against the robot's links other than the wrist it is mounted on.
Transforms are updated in place each frame.

"Keeps a clearance c" is a collision query on copies of the moving objects grown by c (the
grown box is conservative at its corners), far cheaper than a distance query; distances are
computed only to report the closest pair.

:meth:`CollisionFilter.filter` takes a candidate configuration and returns one that is safe:
the candidate itself, or the furthest point toward it from the last safe configuration
(found by bisection), recording an event with the pair of objects and the distance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import fcl
import numpy as np
import pinocchio as pin

from robot.model.collision_shapes import MovingSet, pairs, segment_pose
from robot.model.kinematics import RobotModel

_LINKS = ("base", "upper-arm", "elbow", "forearm", "wrist")


@dataclass(frozen=True, slots=True)
class Clearance:
    """The closest pair at a configuration: distance [m] (FCL reports -1 for objects in
    contact) and the two object names."""

    distance: float
    pair: tuple[str, str]


@dataclass(frozen=True, slots=True)
class CollisionEvent:
    """A candidate configuration the filter refused. distance [m] of the closest pair;
    fraction of the step toward the candidate that was kept (0: held)."""

    pair: tuple[str, str]
    distance: float
    fraction: float


class CollisionFilter:
    """Collision checks of ``model``'s robot, cabin and pilot against its cell's scene.

    clearances: extra clearances [m] (besides the cell's margin) for which :meth:`safe` keeps
    grown copies ready; bisection_steps: refinement of a scaled-back step.
    """

    def __init__(self, model: RobotModel, clearances: tuple[float, ...] = (),
                 bisection_steps: int = 5):
        self.model = model
        geometry = model.cell.collision
        self.margin = geometry.margin
        self.bisection_steps = bisection_steps
        self._cabin_center = np.array(geometry.cabin_center)
        self._names: dict[int, str] = {}
        self._scene = fcl.DynamicAABBTreeCollisionManager()
        self._base_scene = fcl.DynamicAABBTreeCollisionManager()
        self._keep: list[object] = []  # shapes named here stay alive, so their ids stay valid
        scene, base_scene = [], []
        for obstacle in geometry.obstacles:
            shape = fcl.Box(*obstacle.size)
            obj = fcl.CollisionObject(shape, fcl.Transform(np.eye(3), np.array(obstacle.center)))
            scene.append(obj)
            if obstacle.name not in geometry.base_stands_on:
                base_scene.append(obj)
            self._name(shape, obstacle.name)
        self._scene.registerObjects(scene)
        self._scene.setup()
        self._base_scene.registerObjects(base_scene)
        self._base_scene.setup()
        # Each capsule is rigid in the frame of the joint that carries it: its pose there is
        # computed once (at neutral), and each query only composes it with the joint's pose.
        m, d = model.model, model.data
        self._joint_ids = [m.getJointId(f"joint_{k}") for k in range(1, 7)]
        carriers = [self._joint_ids[k] for k in (0, 1, 2, 3, 5)]
        lengths, self._capsules = [], []
        for (a, b), joint in pairs(self._segments(model.cell.neutral), carriers):
            rotation, middle, length = segment_pose(a, b)
            lengths.append(max(length, 1e-3))
            local = d.oMi[joint].actInv(pin.SE3(rotation, middle))
            self._capsules.append((joint, local))
        args = (geometry.link_radii, lengths, geometry.cabin_size, geometry.pilot_radius)
        self._exact = MovingSet(*args, 0.0)
        # The distance queries: the scene against the moving set, the base against what it
        # does not stand on; only scenes with something in them (FCL's distance to an empty
        # one is its initial value, between no objects).
        self._queries = [(fixed, moving) for fixed, moving, objects in (
            (self._scene, self._exact.manager, scene),
            (self._base_scene, self._exact.base, base_scene)) if objects]
        for shape, name in pairs(self._exact.link_shapes, _LINKS):
            self._name(shape, name)
        self._name(self._exact.cabin_shape, "cabin")
        self._name(self._exact.pilot_shape, "pilot")
        # The joint each moving shape is fixed to, for the gradients of the distances.
        wrist = m.frames[model.frame_ids["cabin"]].parentJoint
        self._carriers = {id(shape): joint for shape, (joint, _) in
                          pairs(self._exact.link_shapes, self._capsules)}
        self._carriers[id(self._exact.cabin_shape)] = wrist
        self._carriers[id(self._exact.pilot_shape)] = wrist
        self._nearest = fcl.DistanceRequest(enable_nearest_points=True)
        self._plain = fcl.DistanceRequest()
        self._grown = {c: MovingSet(*args, self.margin + c) for c in (0.0, *clearances)}
        self._pose_q: np.ndarray | None = None  # pragma: no mutate (cache)
        self._pose: tuple | None = None  # pragma: no mutate (cache)
        self._placed: dict[int, np.ndarray] = {}
        self._last_safe: np.ndarray | None = None
        self.events: list[CollisionEvent] = []

    def _name(self, shape: object, name: str) -> None:
        self._keep.append(shape)
        self._names[id(shape)] = name

    def _segments(self, q: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        m, d = self.model.model, self.model.data
        pin.framesForwardKinematics(m, d, q)
        ids = self._joint_ids
        joints = [d.oMi[j].translation.copy() for j in ids]
        base_axis = d.oMi[ids[0]].rotation[:, 2]
        flange = d.oMf[self.model.frame_ids["flange"]].translation.copy()
        return [(joints[0] + 0.5 * base_axis, joints[1]), (joints[1], joints[2]),
                (joints[2], joints[3]), (joints[3], joints[4]), (joints[4], flange)]

    # Lines marked "no mutate (cache)" decide whether a pose computed before is used again.
    # Left out of mutation testing: a change that turns a reuse into a recomputation costs
    # only time and cannot be observed; one that reuses a stale pose fails every distance
    # test (measured before the lines were marked).

    def _transforms(self, q: np.ndarray) -> tuple:
        """FCL transforms of the links, the cabin and the pilot at q (cached for the last q)."""
        if self._pose_q is not None and np.array_equal(q, self._pose_q):  # pragma: no mutate (cache)
            return self._pose
        m, data = self.model.model, self.model.data
        pin.framesForwardKinematics(m, data, q)
        link_tfs = []
        for joint, local in self._capsules:
            pose = data.oMi[joint] * local
            link_tfs.append(fcl.Transform(pose.rotation, pose.translation))
        cabin = data.oMf[self.model.frame_ids["cabin"]]
        head = data.oMf[self.model.frame_ids["head"]]
        cabin_tf = fcl.Transform(cabin.rotation, cabin.act(self._cabin_center))
        pilot_tf = fcl.Transform(np.eye(3), head.translation.copy())
        self._pose_q, self._pose = q.copy(), (link_tfs, cabin_tf, pilot_tf)  # pragma: no mutate (cache)
        return self._pose

    def _place(self, q: np.ndarray, moving: MovingSet) -> None:
        """Places one set of moving objects at q (each set only when it is queried)."""
        q = np.asarray(q, dtype=float)
        placed = self._placed.get(id(moving))  # pragma: no mutate (cache)
        if placed is not None and np.array_equal(q, placed):  # pragma: no mutate (cache)
            return
        moving.place(*self._transforms(q))
        self._placed[id(moving)] = q.copy()  # pragma: no mutate (cache)

    SELF_CARRIERS = (1, 2, 3, 4)
    """Per robot link the cabin is checked against (base, upper arm, elbow, forearm), the
    index in q of the joint that carries it: the pair's distance depends only on the axes
    after it."""

    def distances(self, q: np.ndarray) -> tuple[Clearance, list[Clearance]]:
        """At configuration q: the closest pair between the moving objects and the scene, and
        the cabin's distance to each robot link it is checked against (in the order of
        :attr:`SELF_CARRIERS`). Distances [m]; FCL reports -1 for objects in contact."""
        self._place(q, self._exact)
        scene = Clearance(math.inf, ("", ""))
        for fixed, moving in self._queries:
            data = fcl.DistanceData()  # distances only, no nearest points
            fixed.distance(moving, data, fcl.defaultDistanceCallback)
            if data.result.min_distance < scene.distance:
                scene = Clearance(data.result.min_distance,
                                  (self._names[id(data.result.o1)],
                                   self._names[id(data.result.o2)]))
        own = []
        for link, shape in pairs(self._exact.links[:-1], self._exact.link_shapes[:-1]):
            distance = fcl.distance(self._exact.cabin, link)
            own.append(Clearance(distance, ("cabin", self._names[id(shape)])))
        return scene, own

    def pair_distances(self, q: np.ndarray) -> np.ndarray:
        """The distances of :meth:`distances` as one vector [m]: the closest scene pair, then
        the cabin to each robot link of :attr:`SELF_CARRIERS` (FCL: -1 in contact)."""
        scene, own = self.distances(q)
        return np.array([scene.distance, *(c.distance for c in own)])

    def separations(self, q: np.ndarray) -> np.ndarray:
        """At configuration q, each obstacle's distance to the moving set (robot links, cabin,
        pilot; in the cell file's order), then the base's to what it does not stand on, then
        the cabin's to each robot link of :attr:`SELF_CARRIERS` [m]: one smooth distance per
        pair of things that can meet (FCL: -1 in contact), where :meth:`pair_distances`
        gives the scene's closest only."""
        return np.array([r.min_distance for r in self._pair_results(q, self._plain)])

    def _pair_results(self, q: np.ndarray, request, pairs: np.ndarray | None = None) -> list:
        """FCL's distance result for each pair of :meth:`separations` at configuration q,
        under ``request`` (None for a pair the boolean mask ``pairs`` leaves out)."""
        self._place(q, self._exact)
        # (manager, object) per obstacle, then the base's; then the cabin to each link.
        queries = [(self._exact.manager, obstacle) for obstacle in self._scene.getObjects()]
        if len(self._queries) > 1:
            queries.append((self._base_scene, self._exact.base))
        results = []
        for k, (manager, obj) in enumerate(queries):
            if pairs is not None and not pairs[k]:
                results.append(None)
                continue
            data = fcl.DistanceData(request)
            manager.distance(obj, data, fcl.defaultDistanceCallback)
            results.append(data.result)
        for k, link in enumerate(self._exact.links[:-1], start=len(queries)):
            if pairs is not None and not pairs[k]:
                results.append(None)
                continue
            result = fcl.DistanceResult()
            fcl.distance(self._exact.cabin, link, request, result)
            results.append(result)
        return results

    def separation_gradients(self, q: np.ndarray, within: float = math.inf,
                             pairs: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`separations` at configuration q [m] and the gradient (pairs, 7) [m per m
        or rad] of those closer than ``within`` [m] (zero rows for the others): for each
        pair the unit vector n between its nearest points (FCL, in the cell frame) on the
        velocity Jacobians of those points (Pinocchio), the first one's less the second's.
        A pair in contact (FCL's -1) has no nearest points: its row comes from one-sided
        differences of the distances. ``pairs`` (a boolean mask): only those are measured,
        the others' distances infinite."""
        q = np.asarray(q, dtype=float)
        m, d = self.model.model, self.model.data
        results = self._pair_results(q, self._nearest, pairs)
        distances = np.array([math.inf if r is None else r.min_distance for r in results])
        gradient = np.zeros((len(results), 7))
        if not np.any(distances < within):
            return distances, gradient
        pin.computeJointJacobians(m, d, q)
        jacobians: dict[int, np.ndarray] = {}

        def along(shape_id: int, point: np.ndarray, n: np.ndarray) -> np.ndarray | None:
            """n · (velocity Jacobian of a point fixed to a moving shape), (7,); None: fixed.
            The point moves at v_joint + ω × r, and n·(ω × r) = (r × n)·ω."""
            joint = self._carriers.get(shape_id)
            if joint is None:
                return None
            jac = jacobians.get(joint)
            if jac is None:
                jac = jacobians[joint] = pin.getJointJacobian(
                    m, d, joint, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            rx, ry, rz = (point - d.oMi[joint].translation).tolist()
            nx, ny, nz = n.tolist()
            lever = np.array((ry * nz - rz * ny, rz * nx - rx * nz, rx * ny - ry * nx))
            return n @ jac[:3] + lever @ jac[3:]

        missing = []
        for k, result in enumerate(results):
            if distances[k] >= within:
                continue
            p1, p2 = (np.asarray(p, dtype=float) for p in result.nearest_points)
            gap = p1 - p2
            length = math.sqrt(float(gap @ gap))
            if distances[k] <= 0.0 or length < 1e-12:
                missing.append(k)
                continue
            n = gap / length
            for shape, point, sign in ((id(result.o1), p1, 1.0), (id(result.o2), p2, -1.0)):
                moved = along(shape, point, n)
                if moved is not None:
                    gradient[k] += sign * moved
        if missing:
            for j in range(7):
                probe = q.copy()
                probe[j] += self.PROBE
                gradient[missing, j] = (self.separations(probe)[missing]
                                        - distances[missing]) / self.PROBE
        return distances, gradient

    PROBE = 1e-4
    """The step [m or rad] of the differences where a pair has no nearest points."""

    def closest_points(self, q: np.ndarray) -> tuple[Clearance, np.ndarray, np.ndarray]:
        """The closest pair of :meth:`separations` at q and its nearest points [m] in the cell
        frame, the first on the first object named (equal points for a pair in contact)."""
        best = min(self._pair_results(q, self._nearest), key=lambda r: r.min_distance)
        p1, p2 = (np.asarray(p, dtype=float).copy() for p in best.nearest_points)
        pair = (self._names[id(best.o1)], self._names[id(best.o2)])
        return Clearance(best.min_distance, pair), p1, p2

    def moving_shapes(self, q: np.ndarray) -> list[tuple[str, object, np.ndarray]]:
        """(name, FCL shape at its true size, 4×4 pose in the cell frame) of each moving
        object at q: the robot's links (capsules along their z axes), the cabin, the pilot."""
        links, cabin, pilot = self._transforms(np.asarray(q, dtype=float))
        shapes = [*self._exact.link_shapes, self._exact.cabin_shape, self._exact.pilot_shape]
        out = []
        for shape, tf in pairs(shapes, [*links, cabin, pilot]):
            pose = np.eye(4)
            pose[:3, :3], pose[:3, 3] = tf.getRotation(), tf.getTranslation()
            out.append((self._names[id(shape)], shape, pose))
        return out

    def clearance(self, q: np.ndarray) -> Clearance:
        """The closest pair at configuration q (distance queries)."""
        scene, own = self.distances(q)
        return min((scene, *own), key=lambda c: c.distance)

    def safe(self, q: np.ndarray, extra: float = 0.0) -> bool:
        """True when nothing comes closer than the margin plus ``extra`` [m] (one of the
        clearances given at construction) at configuration q."""
        if not np.isfinite(q).all():
            return False
        grown = self._grown[extra]
        self._place(q, grown)
        data = fcl.CollisionData()
        self._scene.collide(grown.manager, data, fcl.defaultCollisionCallback)
        if data.result.is_collision:
            return False
        data = fcl.CollisionData()
        self._base_scene.collide(grown.base, data, fcl.defaultCollisionCallback)
        if data.result.is_collision:
            return False
        return not any(fcl.collide(grown.cabin_core, link) for link in grown.links[:-1])

    DISTANCE_TOLERANCE = 1e-3
    """Taken off every measured distance [m], for FCL's distance accuracy."""

    def keeps_margin(self, q: np.ndarray) -> bool:
        """True when nothing comes closer than the margin at configuration q: the grown-copy
        query first, and where it says no (its grown box reaches further than the margin at
        its edges and corners), the distances themselves."""
        if self.safe(q):
            return True
        return bool(np.isfinite(q).all()) and (
            self.clearance(q).distance >= self.margin + self.DISTANCE_TOLERANCE)

    def reset(self, q: np.ndarray) -> None:
        """Starts from a configuration known to be safe (the neutral pose, typically)."""
        self._last_safe = np.array(q, dtype=float)
        self.events.clear()

    def filter(self, candidate: np.ndarray) -> np.ndarray:
        """A safe configuration: ``candidate`` if it keeps the margin, else the furthest
        point toward it from the last safe configuration (an event is recorded). Only the
        configurations are checked, not the path between them: the caller keeps a clearance
        for that."""
        if self._last_safe is None:
            raise RuntimeError("CollisionFilter.filter before reset")
        candidate = np.asarray(candidate, dtype=float)
        if np.isfinite(candidate).all():
            if self.keeps_margin(candidate):
                self._last_safe = candidate.copy()
                return candidate
            clearance = self.clearance(candidate)
        else:
            clearance = Clearance(float("nan"), ("input", "non-finite"))
            candidate = self._last_safe
        lo, hi = 0.0, 1.0
        start = self._last_safe
        for _ in range(self.bisection_steps):
            mid = (lo + hi) / 2
            if self.keeps_margin(start + mid * (candidate - start)):
                lo = mid
            else:
                hi = mid
        result = start + lo * (candidate - start)
        self.events.append(CollisionEvent(clearance.pair, clearance.distance, lo))
        self._last_safe = result.copy()
        return result

    def accept(self, q: np.ndarray) -> None:
        """Makes q (verified safe by the caller) the last safe configuration."""
        self._last_safe = np.array(q, dtype=float)
