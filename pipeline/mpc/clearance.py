"""The joint-space MPC's collision clearance: each pair of the collision filter's
separations (each obstacle and the moving set, the base and the scene it does not stand on,
the cabin and each robot link) near its required clearance, its FCL distance linearised, as
constraint rows on the plan: at every step's end, and at the stop points of the first steps'
ends.

The required clearance is what the robot stage's own check asks (boxes grown by the margin
and its prediction clearance, which reach up to √3 of that at their corners) and a reserve.
The robot stage passes a frame only if the trajectory limiter's stop point keeps it too:
where the axes come to rest braking each on its own from the frame's end. With the cell's
jerk that point runs up to 0.7 rad ahead of a fast axis and cannot be moved within a frame,
so the plan keeps it clear over its first :data:`STOP_STEPS` step ends, the braking offset
linearised about the nominal's. An obstacle's distance is to the closest moving part: a part
coming at it from behind a closer one is seen when it becomes the closest; the robot stage's
collision filter after the MPC is the safety net (the chain's hostile-input test). Distances
and gradients: :meth:`robot.model.collision.CollisionFilter.separation_gradients` (FCL's
nearest points on Pinocchio's Jacobians), at the current configuration and at the first
step's stop point.
"""

from __future__ import annotations

import math

import numpy as np

from robot.model.clearance_anchor import chain_levers
from robot.model.collision import CollisionFilter
from robot.motion.stage import RobotMotionStage
from robot.motion.trajectory import braking_limits
from robot.speed_window import stopping_offset

ACTIVE = 1.0
"""A pair within this distance [m] of its required clearance is a constraint."""

STOP_ACTIVE = 0.5
"""A pair within this distance [m] of its required clearance at the first step's stop point
is a constraint at the stop points."""

STOP_STEPS = 10
"""The steps (four frames and six of 50 ms: 0.37 s) at whose ends the stop point is kept
clear."""

RESERVE = 0.02
"""Kept beyond what the robot stage's check asks [m]."""

_PROBE = 1e-4
"""The step [m/s, m/s²] of the braking offset's differences."""

_MOVES = 1e-3
"""A pair whose gradient is smaller than this [m per m or rad] is one no axis moves (the
cabin and the link it is fixed to): it constrains nothing."""


class MpcClearance:
    """Clearance rows for the robot of ``collision``'s model."""

    def __init__(self, collision: CollisionFilter, stop_steps: int = STOP_STEPS):
        self.collision = collision
        self.stop_steps = stop_steps
        """The steps at whose ends the stop point is kept clear (0: none)."""
        cell = collision.model.cell
        self._a_stop, self._j_stop = (limit.tolist() for limit in braking_limits(cell))
        self._lower, self._upper = cell.lower, cell.upper
        self._v_max = np.array([a.speed for a in cell.axes])
        self._levers = chain_levers(collision.model)
        grown = collision.margin + RobotMotionStage.PREDICTION_CLEARANCE
        self.required = math.sqrt(3.0) * grown + RESERVE
        self.rows = 0
        """Clearance rows of the last frame (step ends and stop points)."""
        self._at: tuple[np.ndarray, np.ndarray] | None = None
        """The configuration of the last :meth:`rows_for` and its distances."""

    def rows_for(self, q: np.ndarray, v: np.ndarray, ends_t: np.ndarray,
                 ends_q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(G, low): G z ≥ low keeps every near pair clear at every step's end, where the
        positions there are q + t_i v + Q_i z (``ends_t`` (steps,), ``ends_q`` (steps, 7,
        nz)); one row per near pair and step it can reach."""
        nz = ends_q.shape[2]
        self.rows = 0
        distances, gradient = self.collision.separation_gradients(q, self.required + ACTIVE)
        self._at = (q.copy(), distances)
        near = np.flatnonzero((distances < self.required + ACTIVE)
                              & (np.linalg.norm(gradient, axis=1) > _MOVES))
        if not len(near):
            return np.zeros((0, nz)), np.zeros(0)
        g, room = gradient[near], distances[near] - self.required
        # d(q_i) ≈ d + g·(t_i v + Q_i z) ≥ required, at each step's end i; a row the axes
        # cannot reach by then at full speed (the linearised distance falls at most
        # Σ|g_j| v_max,j per second) never binds and is left out.
        reach = np.abs(g) @ self._v_max
        pairs, steps = np.nonzero(room[:, None] < reach[:, None] * ends_t[None, :])
        lin = np.einsum("rj,rjk->rk", g[pairs], ends_q[steps])
        low = self.required - distances[near][pairs] - (g[pairs] * v).sum(axis=1) * ends_t[steps]
        self.rows = len(lin)
        return lin, low

    def _stop_offsets(self, v: np.ndarray, a: np.ndarray) -> tuple[np.ndarray, ...]:
        """Per axis, the trajectory limiter's braking offset at velocity v and acceleration
        a, and its derivatives in each (one-sided differences, away from the turn at rest)."""
        offset, dv, da = np.empty(7), np.empty(7), np.empty(7)
        for j, (vj, aj, a_max, j_max) in enumerate(zip(v.tolist(), a.tolist(), self._a_stop,
                                                       self._j_stop, strict=True)):
            offset[j] = stopping_offset(vj, aj, a_max, j_max)
            moving = vj if vj != 0 else aj  # at rest the braking direction follows a
            step = _PROBE if moving >= 0 else -_PROBE
            dv[j] = (stopping_offset(vj + step, aj, a_max, j_max) - offset[j]) / step
            step = _PROBE if aj >= 0 else -_PROBE
            da[j] = (stopping_offset(vj, aj + step, a_max, j_max) - offset[j]) / step
        return offset, dv, da

    def stop_rows(self, nominal: list[tuple[np.ndarray, np.ndarray, np.ndarray]],
                  q_ends: list[tuple[np.ndarray, np.ndarray]],
                  v_ends: list[tuple[np.ndarray, np.ndarray]],
                  a_lins: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        """(G, low): G z ≥ low keeps the near pairs clear at the stop points of the first
        steps' ends. Per step: its end's nominal (q, v, a) in ``nominal``; its position and
        velocity affine in z, (offset, (7, nz) map) in ``q_ends`` and ``v_ends``; its
        acceleration ``a_lins`` z. The distances and their gradient are taken at the first
        step's nominal stop point and linearised from there for the others."""
        nz = a_lins[0].shape[1]
        none = np.zeros((0, nz)), np.zeros(0)
        q_0, v_0, a_0 = nominal[0]
        first = np.clip(q_0 + self._stop_offsets(v_0, a_0)[0], self._lower, self._upper)
        if self._at is not None:
            # Screened first on the current configuration's distances, bounded (no point
            # moves further than the chain levers allow; a linear estimate would miss a
            # part swinging in behind the closest): the FCL query at the stop point only
            # for the pairs that may be near there.
            q, d_q = self._at
            maybe = d_q - self._levers @ np.abs(first - q) < self.required + STOP_ACTIVE
            if not maybe.any():
                return none
        else:
            maybe = None
        distances, gradient = self.collision.separation_gradients(
            first, self.required + STOP_ACTIVE, maybe)
        near = np.flatnonzero((distances < self.required + STOP_ACTIVE)
                              & (np.linalg.norm(gradient, axis=1) > _MOVES))
        if not len(near):
            return none
        g, d = gradient[near], distances[near]
        rows, lows = [], []
        for (_, v_n, a_n), q_end, v_end, a_lin in zip(nominal, q_ends, v_ends, a_lins,
                                                       strict=True):
            offset, dv, da = self._stop_offsets(v_n, a_n)
            # stop(z) ≈ q_end + offset + dv (v_end − v_n) + da (a − a_n), affine in z.
            lin = q_end[1] + dv[:, None] * v_end[1] + da[:, None] * a_lin
            off = q_end[0] + offset + dv * (v_end[0] - v_n) - da * a_n
            rows.append(g @ lin)
            lows.append(self.required - d + g @ (first - off))
        self.rows += len(near) * len(rows)
        return np.vstack(rows), np.concatenate(lows)
