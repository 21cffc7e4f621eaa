"""The MPC's terminal set: from the horizon's end, each axis's stop point as the trajectory
limiter after the MPC computes it (:func:`robot.speed_window.stopping_offset`, the robot
stage's definition, which the clearance rows keep clear too) inside the plan's position
bounds, as two linear rows per axis: q + τ·v and q + τ·v + κ·a (the end's position, speed
and acceleration). Both inside the bounds means max(τv, τv + κa) stays under the upper one
and min(τv, τv + κa) over the lower: the acceleration counts where it pushes on toward a
limit."""

from __future__ import annotations

import numpy as np

from robot.speed_window import stopping_offset


def stopping_time(v_plan: np.ndarray, a_stop: np.ndarray, j_stop: np.ndarray) -> np.ndarray:
    """Per axis, τ [s] such that q + τ·v bounds the trajectory limiter's stop point
    (:func:`robot.speed_window.stopping_offset`, braking within ``a_stop`` and ``j_stop``)
    of an axis at q moving at v with no acceleration, for any |v| ≤ ``v_plan``: the stop
    distance v²/(2a) + v·a/j is convex in v and 0 at rest, so it lies under its chord,
    v·(v_plan/(2a) + a/j)."""
    return v_plan / (2 * a_stop) + a_stop / j_stop


def acceleration_reach(v_plan: np.ndarray, a_plan: np.ndarray, a_stop: np.ndarray,
                       j_stop: np.ndarray, tau: np.ndarray, grid: int = 40) -> np.ndarray:
    """Per axis, κ [s²] such that q + τ·v + κ·max(a, 0) bounds the trajectory limiter's stop
    point of an axis at q moving at 0 ≤ v ≤ ``v_plan`` with acceleration a ≤ ``a_plan``
    pushing on toward its direction of motion (``tau`` from :func:`stopping_time`): the
    largest (stop − τ·v)/a on a grid of (v, a), 2 % added for what lies between its nodes."""
    out = np.zeros(len(v_plan))
    for k, (v_top, a_top, a, j, t) in enumerate(zip(v_plan, a_plan, a_stop, j_stop, tau,
                                                   strict=True)):
        worst = 0.0
        for v in np.linspace(0.0, v_top, grid + 1):
            for acc in np.linspace(a_top / grid, a_top, grid):
                worst = max(worst, (stopping_offset(v, acc, a, j) - t * v) / acc)
        out[k] = 1.02 * worst
    return out


def terminal_rows(end_q: np.ndarray, end_v: np.ndarray, end_a: np.ndarray, v_plan: np.ndarray,
                  a_plan: np.ndarray, a_stop: np.ndarray,
                  j_stop: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(rows (14, n), τ (7,)): the terminal set's rows on the decision variables, given the
    end's position, velocity and acceleration as their linear parts (7, n) (each less its
    constant part: the stop point is q + (T + τ)·v plus these rows); the plan's speed and
    acceleration limits, the limiter's acceleration and jerk."""
    tau = stopping_time(v_plan, a_stop, j_stop)
    kappa = acceleration_reach(v_plan, a_plan, a_stop, j_stop, tau)
    rows = end_q + tau[:, None] * end_v
    return np.vstack((rows, rows + kappa[:, None] * end_a)), tau
