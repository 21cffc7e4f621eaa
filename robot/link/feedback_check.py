"""Whether the robot can have sent a controller message: the bridge believes no feedback the
robot cannot have reached.

Within a session, or renumbered while streaming, each axis reported must be within what it
can travel at full speed (the cell's, times the bridge's speed tolerance) since the last
message taken (a cycle at least: in lockstep a controller cycle takes less than its own
time; never by the message's own numbering, which a sender chooses), plus
:data:`POSITION_SLACK`. After the controller's timeout (a new session, or the old one
resumed) a controller has ended its EGM session and holds its robot where the last
reference left it: between its last feedback and the last reference sent, within
:data:`NEW_SESSION_SLACK`. Before anything is known, anything is.
"""

from __future__ import annotations

import math

import numpy as np

from robot.cell import Cell
from robot.link.egm import ROBOT, ControllerMessage

POSITION_SLACK = 1e-3
"""What a reported axis may be off the reach of full speed [m, rad] (rounding, the clock's
jitter)."""
NEW_SESSION_SLACK = 0.02
"""How far [m, rad] a new session's first feedback may be from where the last session left
the robot (between its last feedback and the last reference)."""


def reported(channel: str, message: ControllerMessage) -> np.ndarray:
    """The seven axes (track [m], joints [rad]) ``message`` of ``channel`` reports (NaN for
    an axis it does not carry)."""
    axes = np.full(7, math.nan)
    if channel == ROBOT and message.joints is not None:
        axes[1:] = message.joints
    if message.track is not None:
        axes[0] = message.track
    return axes


class FeedbackCheck:
    """The check for ``cell`` with the bridge's ``speed_tolerance`` at the controller's
    ``cycle`` [s]."""

    def __init__(self, cell: Cell, speed_tolerance: float, cycle: float):
        self.reach_per_s = np.array([a.speed for a in cell.axes]) * speed_tolerance
        self.cycle = cycle

    def problem(self, axes: np.ndarray, known: np.ndarray, sent: np.ndarray | None,
                elapsed: float, silent: bool) -> str | None:
        """Why the robot cannot have reported ``axes`` (None if it can): ``known`` the last
        verified feedback, ``sent`` the last reference sent (None if none), ``elapsed`` [s]
        since the last message taken, ``silent`` whether the controller was silent beyond its
        timeout."""
        both = np.isfinite(axes) & np.isfinite(known)
        if not both.any():
            return None
        if silent:
            sent = known if sent is None else sent
            low, high = np.fmin(known, sent), np.fmax(known, sent)
            off = np.maximum(np.maximum(low - axes, axes - high), 0.0)
            reach = np.full(7, NEW_SESSION_SLACK)
        else:
            off = np.abs(axes - known)
            reach = self.reach_per_s * max(elapsed, self.cycle) + POSITION_SLACK
        beyond = both & (off > reach)
        if not beyond.any():
            return None
        axis = int(np.argmax(np.where(beyond, off - reach, -np.inf)))
        name = "track" if axis == 0 else f"joint {axis}"
        return (f"{name} at {axes[axis]:.4f}, {off[axis]:.4f} from where the robot can be "
                f"(at most {reach[axis]:.4f})")
