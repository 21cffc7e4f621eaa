"""The robot model in Pinocchio: the track, six revolute joints, flange, cabin and head frames.

Built from the cell description, not from a URDF: the track is a prismatic joint along the
base x axis, each robot joint a revolute joint about its local z axis placed by the DH row
before it (standard convention, so joint i turns by θ_i inside Rz(θ_i + offset_i)). The cell
frame's origin is the centre of the robot base with the carriage at its neutral position.
Configuration q = (track [m], q1..q6 [rad]).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from robot.cell import Cell

FRAMES = ("flange", "cabin", "head")


def _se3(matrix: np.ndarray) -> pin.SE3:
    return pin.SE3(np.ascontiguousarray(matrix[:3, :3]), np.ascontiguousarray(matrix[:3, 3]))


class RobotModel:
    """Forward kinematics and Jacobians of a cell's robot on its track."""

    def __init__(self, cell: Cell):
        self.cell = cell
        model = pin.Model()
        base = pin.SE3(np.eye(3), np.array((-cell.track_neutral, 0.0, 0.0)))
        parent = model.addJoint(0, pin.JointModelPX(), base, "track")
        placement = pin.SE3.Identity()
        for k, row in enumerate(cell.dh, start=1):
            parent = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint_{k}")
            placement = _se3(row.transform(0.0))
        flange = model.addFrame(pin.Frame("flange", parent, 0, placement, pin.FrameType.OP_FRAME))
        cabin_placement = placement * _se3(cell.mount)
        cabin = model.addFrame(pin.Frame("cabin", parent, flange, cabin_placement,
                                         pin.FrameType.OP_FRAME))
        head = pin.SE3(np.eye(3), cell.head)
        model.addFrame(pin.Frame("head", parent, cabin, cabin_placement * head,
                                 pin.FrameType.OP_FRAME))
        model.lowerPositionLimit = cell.lower
        model.upperPositionLimit = cell.upper
        self.model = model
        self.data = model.createData()
        self.frame_ids = {name: model.getFrameId(name) for name in FRAMES}

    @property
    def nq(self) -> int:
        return self.model.nq

    def pose(self, q: np.ndarray, frame: str = "head") -> np.ndarray:
        """4×4 pose of ``frame`` in the cell frame at configuration q."""
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        return self.data.oMf[self.frame_ids[frame]].homogeneous.copy()

    def poses(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """4×4 poses of every named frame at q (one kinematics pass)."""
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        return {name: self.data.oMf[fid].homogeneous.copy() for name, fid in self.frame_ids.items()}

    def jacobian(self, q: np.ndarray, frame: str = "head") -> np.ndarray:
        """6×7 Jacobian of ``frame`` (linear rows first) in the cell-aligned frame at the
        frame's origin (Pinocchio's LOCAL_WORLD_ALIGNED), at q."""
        q = np.asarray(q, dtype=float)
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        return pin.getFrameJacobian(self.model, self.data, self.frame_ids[frame],
                                    pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)


def dh_flange(cell: Cell, q: np.ndarray) -> np.ndarray:
    """Flange pose from the DH chain alone (the reference the Pinocchio model is checked
    against): track translation along x, then the six DH transforms."""
    pose = np.eye(4)
    pose[0, 3] = q[0] - cell.track_neutral
    for row, theta in zip(cell.dh, q[1:], strict=True):
        pose = pose @ row.transform(theta)
    return pose
