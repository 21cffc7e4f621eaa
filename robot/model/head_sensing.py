"""What the pilot's head senses as a function of the axes' motion, and its linearisation: the
prediction model of joint-space motion cueing.

For axis positions q, velocities v and accelerations a (track [m, m/s, m/s²], joints [rad,
rad/s, rad/s²]) the head frame's

- specific force f: its classical acceleration less gravity, in the pilot's body axes (x
  forward, y right, z down) [m/s²], (0, 0, −g) at rest;
- angular velocity ω in the same axes [rad/s];

the quantities :mod:`robot.model.head_motion` measures from a series of positions, here from
one state, with their Jacobians with respect to q, v and a (ω does not depend on a), from
Pinocchio's kinematic derivatives: the classical acceleration is the spatial one plus ω × v
(both in the head frame), and gravity, fixed in the cell, turns with the head.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from aircraft.attitude import euler
from aircraft.units import G0
from robot.model.head_motion import CELL_TO_BODY
from robot.model.kinematics import RobotModel

_LOCAL = pin.ReferenceFrame.LOCAL
_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def _skew(u: np.ndarray) -> np.ndarray:
    return np.array(((0.0, -u[2], u[1]), (u[2], 0.0, -u[0]), (-u[1], u[0], 0.0)))


@dataclass(frozen=True, slots=True)
class HeadSensing:
    """f [m/s²] and ω [rad/s] in the pilot's body axes (3,), and their Jacobians (3, 7):
    df_dq, df_dv, df_da, domega_dq, domega_dv (domega_da is zero)."""

    f: np.ndarray
    omega: np.ndarray
    df_dq: np.ndarray
    df_dv: np.ndarray
    df_da: np.ndarray
    domega_dq: np.ndarray
    domega_dv: np.ndarray


@dataclass(frozen=True, slots=True)
class HeadState:
    """The head at one state (q, v, a): its displacement from the neutral head point [m],
    velocity [m/s] and acceleration [m/s²] in the cell frame; its attitude relative to
    neutral (roll, pitch, yaw; the aircraft's convention, :mod:`aircraft.attitude`) [rad];
    f [m/s²] and ω [rad/s] in the pilot's body axes, as :meth:`HeadSensingModel.at`."""

    displacement: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    attitude: np.ndarray
    f: np.ndarray
    omega: np.ndarray


class HeadSensingModel:
    """The head's specific force and angular velocity for the robot of ``model``."""

    def __init__(self, model: RobotModel):
        self.model = model
        self._fid = model.frame_ids["head"]
        neutral_pose = model.pose(model.cell.neutral, "head")
        neutral = neutral_pose[:3, :3]
        self._neutral_point = neutral_pose[:3, 3].copy()
        self._neutral_rotation = neutral.copy()
        # Head-frame coordinates to the pilot's body axes: the head's axes at neutral are the
        # cell's (x forward, y left, z up), then z down and y right.
        self._to_body = CELL_TO_BODY @ neutral
        self._gravity = np.array((0.0, 0.0, G0))  # f = a − g with g = (0, 0, −G0)

    def at(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(f, ω) of the state (q, v, a)."""
        m, d = self.model.model, self.model.data
        pin.forwardKinematics(m, d, q, v, a)
        pin.updateFramePlacement(m, d, self._fid)
        rotation = d.oMf[self._fid].rotation
        velocity = pin.getFrameVelocity(m, d, self._fid, _LOCAL)
        acceleration = pin.getFrameClassicalAcceleration(m, d, self._fid, _LOCAL)
        f = acceleration.linear + rotation.T @ self._gravity
        return self._to_body @ f, self._to_body @ velocity.angular

    def state(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> HeadState:
        """Where the head is, how it moves and what the pilot there feels at (q, v, a)."""
        m, d, fid = self.model.model, self.model.data, self._fid
        pin.forwardKinematics(m, d, q, v, a)
        pin.updateFramePlacement(m, d, fid)
        rotation = d.oMf[fid].rotation
        velocity = pin.getFrameVelocity(m, d, fid, _ALIGNED)
        acceleration = pin.getFrameClassicalAcceleration(m, d, fid, _ALIGNED).linear
        body = self._to_body
        f = body @ (rotation.T @ (acceleration + self._gravity))
        omega = body @ (rotation.T @ velocity.angular)
        relative = rotation @ self._neutral_rotation.T
        attitude = euler(CELL_TO_BODY @ relative @ CELL_TO_BODY)
        return HeadState(d.oMf[fid].translation - self._neutral_point, velocity.linear.copy(),
                         acceleration.copy(), attitude, f, omega)

    def linearised(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> HeadSensing:
        """(f, ω) of the state (q, v, a) and their Jacobians there."""
        m, d, fid = self.model.model, self.model.data, self._fid
        pin.computeForwardKinematicsDerivatives(m, d, q, v, a)
        pin.updateFramePlacement(m, d, fid)
        rotation = d.oMf[fid].rotation
        velocity = pin.getFrameVelocity(m, d, fid, _LOCAL)
        spatial = pin.getFrameAcceleration(m, d, fid, _LOCAL)
        _, da_dq, da_dv, da_da = pin.getFrameAccelerationDerivatives(m, d, fid, _LOCAL)
        dv_dq, dv_dv = pin.getFrameVelocityDerivatives(m, d, fid, _LOCAL)
        w, linear = velocity.angular, velocity.linear
        gravity = rotation.T @ self._gravity
        jacobian_w = dv_dv[3:]
        # a_classical = a_spatial + ω × v; gravity in head axes turns by −δθ × g, δθ = J_ω δq.
        skew_w, skew_v = _skew(w), _skew(linear)
        df_dq = (da_dq[:3] + skew_w @ dv_dq[:3] - skew_v @ dv_dq[3:]
                 + _skew(gravity) @ jacobian_w)
        df_dv = da_dv[:3] + skew_w @ dv_dv[:3] - skew_v @ jacobian_w
        f = spatial.linear + skew_w @ linear + gravity
        body = self._to_body
        return HeadSensing(body @ f, body @ w, body @ df_dq, body @ df_dv, body @ da_da[:3],
                           body @ dv_dq[3:], body @ jacobian_w)
