"""Tilt coordination: rendering sustained specific force with gravity, below perception.

The washout proposes a tilt (roll, pitch) [rad]; the coordinator follows it at a rate of at
most ``rate_limit`` [rad/s] (3°/s by default, below the canal threshold), so the rotation
itself is not perceived. What the limited tilt cannot render in time is dropped, not pushed
into the translational channel: the workspace stays as the washout planned it.
"""

from __future__ import annotations

import math

import numpy as np

from aircraft.flight_model import FRAME_DT


class TiltCoordinator:
    """Rate-limited tracking of the tilt targets. dt: frame period [s]."""

    def __init__(self, rate_limit: float = math.radians(3.0), dt: float = FRAME_DT):
        self.rate_limit = rate_limit
        self.dt = dt
        self._step = rate_limit * dt
        self.roll = 0.0
        self.pitch = 0.0

    def reset(self, roll: float = 0.0, pitch: float = 0.0) -> None:
        """Starts at the given tilt [rad] (the trimmed steady state)."""
        self.roll, self.pitch = roll, pitch

    def step(self, roll_target: float, pitch_target: float) -> tuple[float, float, float, float]:
        """(roll, pitch, roll rate, pitch rate) after one frame [rad, rad/s]."""
        lim = self._step
        d_roll = min(lim, max(-lim, roll_target - self.roll))
        d_pitch = min(lim, max(-lim, pitch_target - self.pitch))
        self.roll += d_roll
        self.pitch += d_pitch
        return self.roll, self.pitch, d_roll / self.dt, d_pitch / self.dt

    def run(self, targets: np.ndarray) -> np.ndarray:
        """(N, 4) of (roll, pitch, roll rate, pitch rate) for targets (N, 2): N calls of step."""
        out = np.empty((len(targets), 4))
        for k, (roll_target, pitch_target) in enumerate(targets.tolist()):
            out[k] = self.step(roll_target, pitch_target)
        return out
