"""The joint command: setpoints of the seven axes on the controller's grid, the value robot
motion makes and the link carries."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

CONTROLLER_CYCLE = 0.004
"""The controller cycle of the mock and of the bridge [s] (4.032 ms on a real IRC5)."""


@dataclass(frozen=True, slots=True)
class JointCommand:
    """Setpoints for the seven axes on the controller grid, starting at time ``t`` [s], one
    every ``cycle`` [s]. positions, velocities, accelerations: (k, 7), track [m, m/s, m/s²]
    then joints [rad, rad/s, rad/s²]."""

    t: float
    cycle: float
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray

    def __len__(self) -> int:
        return len(self.positions)


def in_force(t: float, commands: Sequence[JointCommand]) -> np.ndarray:
    """The setpoint in force at ``t`` [s] among ``commands`` (joint commands in time order):
    the last for a time at or before ``t``; before them all, the first."""
    best = commands[0].positions[0]
    for command in commands:
        times = command.t + command.cycle * np.arange(len(command))
        k = int(np.searchsorted(times, t, side="right")) - 1
        if k >= 0:
            best = command.positions[k]
    return best
