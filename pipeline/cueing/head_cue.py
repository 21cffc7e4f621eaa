"""HeadCue: what the cueing stage asks of the motion platform, once per 60 Hz frame.

Frames and conventions:

- The cueing frame, in which the washout works, has the aircraft's axes carried to the
  simulator: x forward, y right, z down. The cell frame (the robot's base frame, ABB
  convention) has x forward along the track, y to the pilot's left, z up; the two differ by
  T = diag(1, -1, -1). Positions, velocities and accelerations of a HeadCue are in the cell
  frame, from the neutral head point, in [m], [m/s], [m/s²].
- Attitudes are Euler angles ZYX in the aircraft's sign convention, relative to the neutral
  cabin attitude: roll (right side down +), pitch (nose up +), yaw (nose right +) [rad];
  ``angular_velocity`` and ``angular_acceleration`` are their rates [rad/s, rad/s²].
  :meth:`HeadCue.rotation` gives the head's orientation as a matrix in the cell frame.
- ``f_*`` are specific forces in the pilot's body axes (x forward, y right, z down) [m/s²];
  ``omega_*`` body rates [rad/s]. ``sensed_*`` are the vestibular outputs in the order of
  :data:`pipeline.cueing.vestibular.AXES`: otoliths x, y, z [m/s², deviation from 1 g], canals
  roll, pitch, yaw [sensed deg/s].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aircraft.attitude import dcm

CUEING_TO_CELL = np.diag([1.0, -1.0, -1.0])
"""Maps a vector from the cueing frame (x fwd, y right, z down) to the cell frame."""


@dataclass(frozen=True, slots=True)
class HeadCue:
    """The desired pilot-head motion at one frame (see the module docstring for frames)."""

    t: float
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    attitude: np.ndarray
    angular_velocity: np.ndarray
    angular_acceleration: np.ndarray
    tilt: np.ndarray
    tilt_rate: np.ndarray
    f_aircraft: np.ndarray
    omega_aircraft: np.ndarray
    f_simulator: np.ndarray
    omega_simulator: np.ndarray
    sensed_aircraft: np.ndarray
    sensed_simulator: np.ndarray
    held: bool

    def rotation(self) -> np.ndarray:
        """Orientation of the head frame in the cell frame (3×3, columns: head axes x
        forward, y left, z up, expressed in cell coordinates)."""
        body_to_cueing = dcm(*self.attitude).T
        return CUEING_TO_CELL @ body_to_cueing @ CUEING_TO_CELL


CUE_FIELDS: tuple[str, ...] = tuple(HeadCue.__dataclass_fields__)
