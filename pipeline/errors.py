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
