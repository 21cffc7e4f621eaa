"""The MPC's pull toward neutral and its terminal cost (:mod:`pipeline.mpc.problem`), as the
Hessian and gradient of a least-squares cost ½|M z + r|², z the horizon's accelerations.

- **Neutral pull**: at each step's end, an axis beyond a band around neutral (a share
  ``neutral_band`` of the way to each working limit) costs neutral·h·(q − edge)², the edge
  being the band's on that side; inside the band it is free. Which axes are beyond is decided
  on the nominal plan (the last solved one), once a frame. With no band every axis is pulled
  toward neutral: the quadratic neutral cost.
- **Terminal cost**: what the neutral, velocity and acceleration terms cost from the
  horizon's end on, each axis brought back to neutral at rest optimally: terminal·x'Px with
  x = (q − edge, v) at the end (its position part beyond the band only) and P the double
  integrator's Riccati solution (:func:`terminal_value`).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import solve_continuous_are

from pipeline.cueing.mpc_params import MpcParams


def terminal_value(params: MpcParams) -> np.ndarray:
    """P (2×2) of the cost x'Px [per axis] of bringing one axis from x = (q − q₀, v) back to
    neutral at rest, optimally, under the cost per second neutral·(q − q₀)² + velocity·v² +
    acceleration·a² (the double integrator's continuous Riccati solution). Without a
    neutral pull nothing brings the position back, and only the stop costs:
    √(velocity·acceleration)·v²."""
    if params.neutral <= 0:
        return np.diag((0.0, np.sqrt(params.velocity * params.acceleration)))
    a = np.array(((0.0, 1.0), (0.0, 0.0)))
    b = np.array(((0.0,), (1.0,)))
    q = np.diag((params.neutral, params.velocity))
    return solve_continuous_are(a, b, q, np.array(((params.acceleration,),)))


def upper_factor(p: np.ndarray) -> np.ndarray:
    """U upper triangular with U'U = p (2×2, positive semi-definite)."""
    u_qq = np.sqrt(max(p[0, 0], 0.0))
    u_qv = p[0, 1] / u_qq if u_qq > 0 else 0.0
    return np.array(((u_qq, u_qv), (0.0, np.sqrt(max(p[1, 1] - u_qv * u_qv, 0.0)))))


class NeutralPull:
    """The pull and the terminal cost of ``params`` for axes with ``neutral``, ``lower`` and
    ``upper`` (7,) over the horizon's ``steps`` [s], whose ends' positions and velocities are
    q + t·v + Q z and v + V z (``ends_t`` (steps,), ``ends_q`` and ``ends_v`` (steps, 7, nz))."""

    def __init__(self, params: MpcParams, neutral: np.ndarray, lower: np.ndarray,
                 upper: np.ndarray, steps: np.ndarray, ends_t: np.ndarray,
                 ends_q: np.ndarray, ends_v: np.ndarray):
        self._band_low = neutral - params.neutral_band * (neutral - lower)
        self._band_high = neutral + params.neutral_band * (upper - neutral)
        self._weight = np.sqrt(2 * params.neutral * steps)[:, None]  # (steps, 1)
        # terminal·x'Px = ½|√(2·terminal)·U x|² with P = U'U, per axis
        (u_qq, u_qv), (_, u_vv) = np.sqrt(2 * params.terminal) * upper_factor(
            terminal_value(params))
        self._factor = u_qq, u_qv, u_vv
        self._ends_t, self._ends_q, self._ends_v = ends_t, ends_q, ends_v
        self._kept: tuple[bytes, np.ndarray, np.ndarray] | None = None

    def terms(self, q: np.ndarray, v: np.ndarray,
              nominal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The cost's Hessian M'M and gradient M'r for axes at q moving at v [m, rad; /s]
        now, the nominal plan's positions at the steps' ends ``nominal`` (steps, 7). M
        depends only on which axes are beyond their band at which steps' ends, which rarely
        changes from frame to frame: it and M'M are kept for the last such pattern."""
        high = nominal >= self._band_high
        low = nominal <= self._band_low
        pulled = high | low
        edge = np.where(high, self._band_high, self._band_low)
        key = pulled.tobytes()
        if self._kept is None or self._kept[0] != key:
            rows = self._rows(pulled)
            self._kept = key, rows, rows.T @ rows
        _, rows, hessian = self._kept
        weight = self._weight * pulled  # (steps, 7)
        u_qq, u_qv, u_vv = self._factor
        beyond = pulled[-1] * u_qq
        offsets = np.concatenate((((q + self._ends_t[:, None] * v - edge) * weight).ravel(),
                                  beyond * (q + self._ends_t[-1] * v - edge[-1]) + u_qv * v,
                                  u_vv * v))
        return hessian, rows.T @ offsets

    def _rows(self, pulled: np.ndarray) -> np.ndarray:
        """M for the pattern ``pulled`` (steps, 7) of axes beyond their band."""
        weight = self._weight * pulled
        u_qq, u_qv, u_vv = self._factor
        qn, vn = self._ends_q[-1], self._ends_v[-1]
        first = (pulled[-1] * u_qq)[:, None] * qn + u_qv * vn
        rows = (self._ends_q * weight[:, :, None]).reshape(-1, qn.shape[-1])
        return np.vstack((rows, first, u_vv * vn))
