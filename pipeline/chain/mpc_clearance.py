"""The joint-space MPC's collision clearance: each pair of the collision filter's
separations (each obstacle and the moving set, the base and the scene it does not stand on,
the cabin and each robot link) near its required clearance, its FCL distance linearised at
the current configuration, as constraint rows on the plan's positions at every step's end.

The required clearance is what the robot stage's own check asks (boxes grown by the margin
and its prediction clearance, which reach up to √3 of that at their corners) and a reserve.
An obstacle's distance is to the closest moving part: a part coming at it from behind a
closer one is seen when it becomes the closest, and the trajectory limiter's stop point
(each axis braking at once) is not modelled; the robot stage's collision filter after the
MPC is the safety net (the chain's hostile-input test). The gradient comes from one-sided
differences of FCL distances: all seven axes after a reset or a frame with no pair near, then
:data:`PROBES_PER_FRAME` axes a frame in turn (the gradient turns slowly; a frame's cost
stays bounded).
"""

from __future__ import annotations

import math

import numpy as np

from robot.model.collision import CollisionFilter
from robot.motion.stage import RobotMotionStage

ACTIVE = 1.0
"""A pair within this distance [m] of its required clearance is a constraint."""

RESERVE = 0.02
"""Kept beyond what the robot stage's check asks [m]."""

PROBES_PER_FRAME = 2
"""Axes whose clearance gradient is refreshed a frame while a pair is near."""

_PROBE = 1e-4
"""The step [m or rad] of the gradient's differences."""


class MpcClearance:
    """Clearance rows for the robot of ``collision``'s model."""

    def __init__(self, collision: CollisionFilter):
        self.collision = collision
        grown = collision.margin + RobotMotionStage.PREDICTION_CLEARANCE
        self.required = math.sqrt(3.0) * grown + RESERVE
        self.rows = 0
        self.reset()

    def reset(self) -> None:
        self._gradient: np.ndarray | None = None
        self._next_probe = 0
        self.rows = 0

    def rows_for(self, q: np.ndarray, v: np.ndarray, ends_t: np.ndarray,
                 ends_q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(G, low): G z ≥ low keeps every near pair clear at every step's end, where the
        positions there are q + t_i v + Q_i z (``ends_t`` (steps,), ``ends_q`` (steps, 7,
        nz)); G has one row per pair and step, pair-major."""
        nz = ends_q.shape[2]
        none = np.zeros((0, nz)), np.zeros(0)
        self.rows = 0
        distances = self.collision.separations(q)
        near = np.flatnonzero(distances < self.required + ACTIVE)
        if not len(near):
            self._gradient = None
            return none
        if self._gradient is None:
            self._gradient = np.empty((len(distances), 7))
            probed = range(7)
        else:
            probed = [(self._next_probe + k) % 7 for k in range(PROBES_PER_FRAME)]
            self._next_probe = (self._next_probe + PROBES_PER_FRAME) % 7
        for j in probed:
            moved = q.copy()
            moved[j] += _PROBE
            self._gradient[:, j] = (self.collision.separations(moved) - distances) / _PROBE
        # A pair no axis moves apart or together (the cabin and the link it is fixed to)
        # constrains nothing.
        near = near[np.linalg.norm(self._gradient[near], axis=1) > 1e-3]
        if not len(near):
            return none
        gradient = self._gradient[near]
        # d(q_i) ≈ d + g·(t_i v + Q_i z) ≥ required, at each step's end i.
        lin = np.einsum("pj,ijk->pik", gradient, ends_q).reshape(-1, nz)
        low = (self.required - distances[near][:, None] - np.outer(gradient @ v, ends_t)).ravel()
        self.rows = len(lin)
        return lin, low
