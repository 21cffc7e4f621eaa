"""What the robot delivers to the pilot's head: the motion of the head frame computed by
forward kinematics from a series of axis positions (commanded setpoints on the controller's
4 ms grid, or the controller's feedback), in the quantities the pilot senses.

- ``attitude``: Euler angles ZYX (roll, pitch, yaw) [rad] of the head relative to its neutral
  orientation, in the aircraft's sign convention (that of the cue's head attitude);
- ``specific_force``: the head's acceleration less gravity, in the pilot's body axes (x
  forward, y right, z down) [m/s²]: (0, 0, −g) at rest;
- ``body_rates``: the head's angular velocity in the same axes [rad/s];
- ``displacement``: the head's displacement from neutral in the cell frame [m].

Accelerations are central second differences of the positions, angular velocities the
rotation between neighbouring samples over their interval, both at the inner samples
(``t[1:-1]``): the series must be evenly spaced.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from aircraft.attitude import euler
from aircraft.units import G0
from robot.model.kinematics import RobotModel

CELL_TO_BODY = np.diag([1.0, -1.0, -1.0])
"""(x fwd, y left, z up) of the cell to (x fwd, y right, z down) of the pilot's body axes."""


@dataclass(frozen=True, slots=True)
class HeadMotion:
    """The head's motion at times ``t`` [s] (see the module docstring); arrays (N, 3)."""

    t: np.ndarray
    displacement: np.ndarray
    attitude: np.ndarray
    specific_force: np.ndarray
    body_rates: np.ndarray


def head_motion(model: RobotModel, t: np.ndarray, q: np.ndarray) -> HeadMotion:
    """The head's motion for axis positions ``q`` (N, 7) [m, rad] at evenly spaced times
    ``t`` (N,) [s], N ≥ 3; the result holds the N − 2 inner samples."""
    t, q = np.asarray(t, dtype=float), np.asarray(q, dtype=float)
    if len(t) < 3 or len(q) != len(t):
        raise ValueError("head_motion needs at least three positions, one per time")
    dt = (t[-1] - t[0]) / (len(t) - 1)
    neutral = model.pose(model.cell.neutral, "head")
    poses = np.array([model.pose(x, "head") for x in q])
    position = poses[:, :3, 3]
    relative = poses[:, :3, :3] @ neutral[:3, :3].T  # cell ← pilot (cell-aligned at neutral)
    acceleration = (position[2:] - 2 * position[1:-1] + position[:-2]) / dt**2
    f_cell = acceleration + np.array((0.0, 0.0, G0))
    f_pilot = np.einsum("nji,nj->ni", relative[1:-1], f_cell)  # R^T f in each sample
    steps = Rotation.from_matrix(np.swapaxes(relative[:-1], 1, 2) @ relative[1:]).as_rotvec() / dt
    omega = 0.5 * (steps[:-1] + steps[1:])  # body rates at the inner samples
    to_aircraft = CELL_TO_BODY @ relative[1:-1] @ CELL_TO_BODY
    return HeadMotion(t=t[1:-1], displacement=position[1:-1] - neutral[:3, 3],
                      attitude=euler(to_aircraft), specific_force=f_pilot @ CELL_TO_BODY,
                      body_rates=omega @ CELL_TO_BODY)
