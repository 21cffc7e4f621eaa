"""The cell drawn in a viser scene: obstacles once, the moving objects (links, cabin, pilot)
placed at each configuration, and the closest pair joined by a line.

Shapes are the collision filter's own, at their true size (capsules between the joint
origins, the cabin box, the pilot's sphere at the head point): what is drawn is what is
checked. Moving objects turn red when their pair is inside the cell's margin. Poses of a
frame go out in one batch (one websocket message).
"""

from __future__ import annotations

import numpy as np
import trimesh
from scipy.spatial.transform import Rotation

from robot.model.collision import CollisionFilter

_OBSTACLE, _ROBOT, _CABIN, _PILOT = (150, 152, 160), (235, 120, 30), (70, 120, 200), (250, 210, 60)
_NEAR = (220, 30, 30)


def _quaternion(rotation: np.ndarray) -> tuple[float, float, float, float]:
    """(w, x, y, z) of a rotation matrix."""
    x, y, z, w = Rotation.from_matrix(rotation).as_quat().tolist()
    return w, x, y, z


class CellScene:
    """The cell of ``collision`` (a :class:`CollisionFilter`) in the viser ``server``'s
    scene."""

    def __init__(self, server, collision: CollisionFilter):
        self.server = server
        self.collision = collision
        self.margin = collision.margin
        geometry = collision.model.cell.collision
        scene = server.scene
        scene.set_up_direction("+z")
        for obstacle in geometry.obstacles:
            scene.add_box(f"/cell/{obstacle.name}", dimensions=tuple(obstacle.size),
                          position=tuple(obstacle.center), color=_OBSTACLE, opacity=0.55
                          if obstacle.name == "wall" else None)
        self._nodes = []
        for name, shape, _ in collision.moving_shapes(collision.model.cell.neutral):
            self._nodes.append(self._add(name, shape))
        self._line = None
        self.closest = None
        self.place(collision.model.cell.neutral)

    def _add(self, name: str, shape):
        scene = self.server.scene
        kind = type(shape).__name__
        if kind == "Capsule":
            mesh = trimesh.creation.capsule(height=shape.lz, radius=shape.radius, count=(24, 24))
            return scene.add_mesh_simple(f"/robot/{name}", mesh.vertices, mesh.faces,
                                         color=_ROBOT)
        if kind == "Box":
            return scene.add_box(f"/robot/{name}", dimensions=tuple(shape.side), color=_CABIN,
                                 opacity=0.8)
        return scene.add_icosphere(f"/robot/{name}", radius=shape.radius, color=_PILOT)

    def place(self, q: np.ndarray) -> None:
        """The moving objects at configuration ``q`` (7,), the closest pair joined."""
        shapes = self.collision.moving_shapes(q)
        clearance, p1, p2 = self.collision.closest_points(q)
        self.closest = clearance
        near = clearance.distance < self.margin
        with self.server.atomic():
            for node, (name, _, pose) in zip(self._nodes, shapes, strict=True):
                node.position = tuple(pose[:3, 3].tolist())
                node.wxyz = _quaternion(pose[:3, :3])
                base = _CABIN if name == "cabin" else _PILOT if name == "pilot" else _ROBOT
                node.color = _NEAR if near and name in clearance.pair else base
            points = np.array([[p1, p2]], dtype=np.float32)
            if self._line is None:
                self._line = self.server.scene.add_line_segments(
                    "/clearance", points=points, colors=_NEAR, thickness=0.02)
            else:
                self._line.points = points
