"""What every washout filter produces, frame by frame: the layout of its output vector.

A washout is a linear system from the conditioned aircraft input u = (ax, ay, az, p, q, r)
(specific force less the 1 g of level flight [m/s²], body rates [rad/s], both scaled) to the
17 outputs below, in the cueing frame: x forward, y right, z down (the aircraft's axes
carried to the simulator; :mod:`pipeline.cueing.head_cue` turns them into the cell frame). The tilt
outputs are targets: :class:`pipeline.cueing.tilt.TiltCoordinator` limits their rate before they are
added to the attitude.
"""

from __future__ import annotations

import abc

from pipeline.cueing.lti import DiscreteLTI

POSITION = slice(0, 3)
"""Head displacement from neutral (x, y, z) [m]."""
VELOCITY = slice(3, 6)
"""Its rate [m/s]."""
ACCELERATION = slice(6, 9)
"""Its second derivative [m/s²]."""
ATTITUDE = slice(9, 12)
"""Rotational-channel Euler angles (roll, pitch, yaw) without the tilt [rad]."""
ATTITUDE_RATE = slice(12, 15)
"""Their rates [rad/s]."""
TILT_TARGET = slice(15, 17)
"""Tilt-coordination targets (roll, pitch) before rate limiting [rad]."""
ROLL_TILT, PITCH_TILT = 15, 16
OUTPUTS = 17

INPUT_NAMES = ("f_x", "f_y", "f_z", "p", "q", "r")
"""The inputs' signal names, in order (specific force [m/s²], body rates [rad/s])."""
OUTPUT_NAMES = ("x", "y", "z", "v_x", "v_y", "v_z", "a_x", "a_y", "a_z",
                "roll", "pitch", "yaw", "roll_rate", "pitch_rate", "yaw_rate",
                "roll_tilt", "pitch_tilt")
"""The outputs' signal names, in the order of the slices above: a washout built from named
blocks (python-control's interconnection) is ordered by these."""

CHANNELS = ("surge-pitch", "sway-roll", "heave", "yaw")
"""The channels an optimal (and GA-tuned) washout is designed in, one LQR problem each."""


class Washout(abc.ABC):
    """A washout filter realised as one discrete LTI system with the output layout above."""

    name: str

    @abc.abstractmethod
    def system(self, dt: float) -> DiscreteLTI:
        """A fresh discrete realisation at frame period ``dt`` [s] (6 inputs, 17 outputs)."""
