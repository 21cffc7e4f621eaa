"""The mock controller's servo and motion supervision, modelled on an IRC5 under EGM joint
control (docs/reference/egm.md).

Per axis, every controller cycle:

- the newest reference (position and speed) passes a delay line (transport and servo lag)
  and a first-order low-pass filter (EGM's reference filter, 20 Hz by default);
- the commanded speed is ``gain · (reference − position) + speed reference`` (proportional
  position gain, speed feed-forward), clamped to the axis's speed and acceleration;
- the position integrates the commanded speed.

Supervision, like the controller's: a reference beyond a working limit, a speed reference
above the axis's, a jump between references larger than full speed allows over the cycles
since the last one (times ``max_step_cycles``), references whose speed changes faster than
the axis can accelerate, a commanded speed beyond the axis's (times the tolerance), or a
position deviation beyond supervision, is a motion fault: the motors go off and the axes
stop where they are. Within the tolerance the drives saturate. Without a new reference the
last one is held.
"""

from __future__ import annotations

import collections
import math

import numpy as np

from robot.cell import Cell
from robot.link.config import MockSettings

MAX_DEVIATION = 0.1
"""Supervision trips when the position lags the filtered reference by more than this many
seconds of full speed (the controller's position-deviation supervision)."""
_NAMES = ("track", "joint 1", "joint 2", "joint 3", "joint 4", "joint 5", "joint 6")


class ServoModel:
    def __init__(self, cell: Cell, settings: MockSettings, start: np.ndarray | None = None):
        self.settings = settings
        self.cycle = settings.cycle
        self.lower, self.upper = cell.lower, cell.upper
        self.v_max = np.array([a.speed for a in cell.axes])
        self.a_max = np.array([a.acceleration for a in cell.axes])
        self._alpha = 1.0 - math.exp(-2 * math.pi * settings.filter_hz * settings.cycle)
        self.reset(cell.neutral if start is None else start)

    def reset(self, position: np.ndarray) -> None:
        """At rest at ``position`` with that as the reference; no fault."""
        self.position = np.array(position, dtype=float)
        self.velocity = np.zeros(7)
        self.reference = self.position.copy()
        self.speed_reference = np.zeros(7)
        self._filtered = self.position.copy()
        self._filtered_speed = np.zeros(7)
        self._delay = collections.deque([(self.reference, self.speed_reference)] *
                                        self.settings.delay_cycles)
        self._cycles_since_reference = 0
        self.fault: str | None = None
        self.max_tracking_error = 0.0
        self.max_jump = 0.0

    @property
    def planned(self) -> np.ndarray:
        """The filtered reference the servo is following (EGM's "planned")."""
        return self._filtered.copy()

    def hold(self) -> None:
        """Holds the current position as the reference (EGM stopped, motors off)."""
        self.reference = self.position.copy()
        self.speed_reference = np.zeros(7)

    def set_reference(self, position: np.ndarray, speed: np.ndarray, steps: int = 1) -> str | None:
        """Takes a new reference, ``steps`` of the sensor's cycles after the last one (more
        than one when replies were lost or came late); returns the fault it causes (None if
        it is acceptable)."""
        if self.fault is not None:
            return self.fault
        tolerance = self.settings.speed_tolerance
        cycles = max(self._cycles_since_reference + 1, steps)
        jump = np.abs(position - self.reference)
        self.max_jump = max(self.max_jump, float((jump / cycles).max()))
        checks = (
            ((position < self.lower - 1e-6) | (position > self.upper + 1e-6),
             "reference beyond the joint limit"),
            (np.abs(speed) > self.v_max * tolerance, "speed reference above the axis's maximum"),
            (jump > self.v_max * self.cycle * cycles * self.settings.max_step_cycles,
             "jump in the reference"),
            (np.abs(speed - self.speed_reference) > self.a_max * tolerance * self.cycle * cycles,
             "the references ask for more acceleration than the axis has"),
        )
        for bad, message in checks:
            if bad.any():
                return self._trip(f"{_NAMES[int(np.argmax(bad))]}: {message}")
        self.reference = np.array(position, dtype=float)
        self.speed_reference = np.array(speed, dtype=float)
        self._cycles_since_reference = 0
        return None

    def _trip(self, fault: str) -> str:
        self.fault = fault
        self.velocity = np.zeros(7)
        self.hold()
        return fault

    def step(self) -> str | None:
        """One controller cycle; returns a fault raised in it (None otherwise)."""
        self._cycles_since_reference += 1
        if self.fault is not None:
            return None
        self._delay.append((self.reference, self.speed_reference))
        reference, speed = self._delay.popleft()
        a = self._alpha
        self._filtered = self._filtered + a * (reference - self._filtered)
        self._filtered_speed = self._filtered_speed + a * (speed - self._filtered_speed)
        tolerance = self.settings.speed_tolerance
        command = self.settings.position_gain * (self._filtered - self.position) + self._filtered_speed
        if (np.abs(command) > self.v_max * tolerance).any():
            axis = int(np.argmax(np.abs(command) / self.v_max))
            return self._trip(f"{_NAMES[axis]}: speed above the axis's maximum")
        deviation = np.abs(self._filtered - self.position)
        if (deviation > self.v_max * MAX_DEVIATION).any():
            axis = int(np.argmax(deviation / self.v_max))
            return self._trip(f"{_NAMES[axis]}: position deviation beyond supervision")
        # The drives saturate at the axis's speed and acceleration.
        step = self.a_max * self.cycle
        command = np.clip(self.velocity + np.clip(command - self.velocity, -step, step),
                          -self.v_max, self.v_max)
        self.velocity = command
        self.position = self.position + command * self.cycle
        self.max_tracking_error = max(self.max_tracking_error,
                                      float(np.abs(self._filtered - self.position).max()))
        return None
