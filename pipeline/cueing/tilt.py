"""Tilt coordination: rendering sustained specific force with gravity, below perception.

The washout proposes a tilt (roll, pitch) [rad]; the coordinator follows it with a rate of at
most ``rate_limit`` [rad/s] (3°/s by default, below the canal threshold) and a rate that
changes by at most ``acceleration_limit`` [rad/s²] a second, so the rotation itself is not
perceived and the tilt has no corners: a rate that jumps from one frame to the next is a
spike of angular acceleration, which the canals sense and the robot turns into jerk. Toward
the target the rate is also no more than the one from which the tilt can stop on it at that
acceleration (relative to the target's own rate, from its last two frames), so a target held
from rest is reached without overshooting; one that moves and then stops can be passed by up
to rate²/(2·acceleration). A target it can reach within a frame under both limits it meets
exactly (no lag where the limits do not bind). What the limited
tilt cannot render in time is dropped, not pushed into the translational channel: the
workspace stays as the washout planned it.
"""

from __future__ import annotations

import math

import numpy as np

from aircraft.flight_model import FRAME_DT


class TiltCoordinator:
    """Rate- and acceleration-limited tracking of the tilt targets. dt: frame period [s]."""

    def __init__(self, rate_limit: float = math.radians(3.0), dt: float = FRAME_DT,
                 acceleration_limit: float = math.radians(6.0)):
        self.rate_limit = rate_limit
        self.acceleration_limit = acceleration_limit
        self.dt = dt
        self.roll = 0.0
        self.pitch = 0.0
        self.roll_rate = 0.0
        self.pitch_rate = 0.0
        self._targets: tuple[float, float] | None = None

    def reset(self, roll: float = 0.0, pitch: float = 0.0) -> None:
        """Starts at rest at the given tilt [rad]."""
        self.roll, self.pitch = roll, pitch
        self.roll_rate = self.pitch_rate = 0.0
        self._targets = None

    def _follow(self, angle: float, rate: float, target: float,
                target_rate: float) -> tuple[float, float]:
        """(angle, rate) after one frame toward ``target``, which moves at ``target_rate``."""
        dt, accel, limit = self.dt, self.acceleration_limit, self.rate_limit
        step = accel * dt
        direct = (target - angle) / dt  # the rate that is on the target at the frame's end
        # Taken when both limits allow it and the tilt can go on with the target from there.
        if abs(direct) <= limit and abs(direct - rate) <= step and abs(direct - target_rate) <= step:
            return target, direct
        # Otherwise: of speeding up toward it, keeping the rate and slowing down (by the
        # acceleration limit), the first after which the tilt can still stop on the target
        # (relative to the target's own motion) by slowing down a step every frame.
        error = target - angle
        toward = 1.0 if error > 0 else -1.0
        for change in (step, 0.0, -step):
            candidate = max(-limit, min(limit, rate + toward * change))
            closing = (candidate - target_rate) * toward
            if abs(error) - closing * dt >= _braking_distance(closing, step, dt):
                return angle + candidate * dt, candidate
        return angle + candidate * dt, candidate

    def step(self, roll_target: float, pitch_target: float) -> tuple[float, float, float, float]:
        """(roll, pitch, roll rate, pitch rate) after one frame [rad, rad/s]; each rate is the
        angle's change over the frame divided by the frame."""
        dt = self.dt
        previous = self._targets if self._targets is not None else (roll_target, pitch_target)
        self._targets = (roll_target, pitch_target)
        self.roll, self.roll_rate = self._follow(self.roll, self.roll_rate, roll_target,
                                                 (roll_target - previous[0]) / dt)
        self.pitch, self.pitch_rate = self._follow(self.pitch, self.pitch_rate, pitch_target,
                                                   (pitch_target - previous[1]) / dt)
        return self.roll, self.pitch, self.roll_rate, self.pitch_rate

    def run(self, targets: np.ndarray) -> np.ndarray:
        """(N, 4) of (roll, pitch, roll rate, pitch rate) for targets (N, 2): N calls of step."""
        out = np.empty((len(targets), 4))
        for k, (roll_target, pitch_target) in enumerate(targets.tolist()):
            out[k] = self.step(roll_target, pitch_target)
        return out


def _braking_distance(closing: float, step: float, dt: float) -> float:
    """How far a tilt closing at ``closing`` [rad/s] still travels if its rate drops by
    ``step`` [rad/s] every frame from the next one on [rad]."""
    if closing <= 0:
        return 0.0
    frames = math.floor(closing / step)
    return dt * (frames * closing - step * frames * (frames + 1) / 2)
