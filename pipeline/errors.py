"""Exceptions of the pipeline package (motion cueing and the stage chain)."""

from __future__ import annotations


class PipelineError(Exception):
    """Base of every error raised by the pipeline package."""


class CueingConfigError(PipelineError):
    """A cueing configuration is malformed or out of range (names the file, key and line)."""


class FilterDesignError(PipelineError):
    """A washout filter could not be designed (Riccati failure, unstable closed loop)."""


class CueInputError(PipelineError):
    """An input to cue is missing, malformed or too short to cue."""


class RunError(PipelineError):
    """A run through the whole chain that started but could not finish (a process of the
    chain ended, the controller did not play the commands); the recording is kept."""


class ControllerStopped(RunError):
    """The controller stopped playing the commands (EGM stopped, in error, or motors off):
    nothing sent after that reaches the robot, so the run ends there and is judged on what
    was played.

    Attributes:
        reason: What the controller reported (its MCI state and fault).
        t: Flight time [s] of the frame at which the run noticed it.
    """

    def __init__(self, reason: str, t: float):
        self.reason, self.t = reason, t
        super().__init__(f"{reason}; noticed at t={t:.1f} s")


class WashoutOverflow(RunError):
    """The washout's output stopped being finite on a finite input (a filter too extreme for
    the input), so the cues from that frame on mean nothing.

    Attributes:
        t: Time of the first such frame in [s].
    """

    def __init__(self, washout: str, t: float):
        self.t = t
        super().__init__(f"the {washout} washout's output is not finite from t={t:.3f} s "
                         "(the filter overflows on this input); no cues written")


class ControlsError(PipelineError):
    """The pilot's controls cannot be read (a joystick or keyboard without pygame)."""


class ViewError(PipelineError):
    """The 3-D view cannot be served (its port taken or not allowed)."""
