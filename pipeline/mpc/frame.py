"""One frame of the joint-space MPC (:class:`pipeline.mpc.problem.JointSpaceMpc`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, slots=True)
class MpcFrame:
    """One frame: the target configuration (7,), the axes' velocity and acceleration there,
    the predicted head specific force and angular velocity (pilot's axes), the solve time
    [s] (the whole frame: linearisation, condensing, QP) and the QP solver's alone (qp_s),
    whether the solve succeeded and whether it was late (past the deadline: the last plan
    continued)."""

    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    specific_force: np.ndarray
    omega: np.ndarray
    solve_s: float
    solved: bool
    late: bool = False
    qp_s: float = 0.0
