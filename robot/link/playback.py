"""Playing a setpoint stream back: its cubic Hermite interpolation at any time, and the
planner-free brake the player falls back on."""

from __future__ import annotations

import collections
from dataclasses import dataclass

import numpy as np

Setpoint = tuple[float, np.ndarray, np.ndarray]
"""One setpoint: time [s, the commands' trajectory clock], positions, velocities (SI)."""


def sample(stream: collections.deque[Setpoint], tau: float) -> tuple[np.ndarray, np.ndarray] | None:
    """The stream at trajectory time tau (cubic Hermite on position and speed between the
    setpoints around it), None if tau is past its end; setpoints wholly before tau are
    dropped from the stream's front."""
    while len(stream) >= 2 and stream[1][0] <= tau:
        stream.popleft()
    if not stream or tau > stream[-1][0] + 1e-9:
        return None
    t0, p0, v0 = stream[0]
    if len(stream) == 1 or tau <= t0:
        return p0.copy(), v0.copy()
    t1, p1, v1 = stream[1]
    h = t1 - t0
    s = (tau - t0) / h
    s2, s3 = s * s, s * s * s
    position = ((2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * h * v0
                + (-2 * s3 + 3 * s2) * p1 + (s3 - s2) * h * v1)
    velocity = ((6 * s2 - 6 * s) * p0 / h + (3 * s2 - 4 * s + 1) * v0
                + (-6 * s2 + 6 * s) * p1 / h + (3 * s2 - 2 * s) * v1)
    return position, velocity


def brake(position: np.ndarray, velocity: np.ndarray, deceleration: np.ndarray,
          cycle: float) -> tuple[np.ndarray, np.ndarray]:
    """One cycle [s] of braking every axis at ``deceleration`` [m/s², rad/s²] toward rest,
    with no planner: the fallback when a jerk-limited stop cannot be computed."""
    step = np.minimum(np.abs(velocity), deceleration * cycle)
    braked = velocity - np.sign(velocity) * step
    return position + 0.5 * (velocity + braked) * cycle, braked


@dataclass(frozen=True, slots=True)
class Reference:
    """One controller cycle's reference: positions and velocities of the seven axes (SI) and
    the player's state."""

    positions: np.ndarray
    velocities: np.ndarray
    state: str
