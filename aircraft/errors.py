"""Exceptions of the aircraft package.

Callers never see a JSBSim exception: every failure of the flight model, of a
scenario file or of a recording surfaces as one of these, with a message that
fits on one line.
"""

from __future__ import annotations


class AircraftError(Exception):
    """Base of every error raised by the aircraft package."""


class UnknownAircraft(AircraftError):
    """The aircraft name is not one of the supported aircraft."""

    def __init__(self, name: str, known: tuple[str, ...]):
        self.name = name
        self.known = known
        super().__init__(f"unknown aircraft '{name}' (supported: {', '.join(known)})")


class UnknownScenario(AircraftError):
    """No shipped scenario and no file has this name (``file``: it was given as a file's path,
    a ``.toml``, that is not there)."""

    def __init__(self, name: str, known: tuple[str, ...], file: bool = False):
        self.name = name
        self.known = known
        if file:
            super().__init__(f"no such scenario file: {name}")
        else:
            super().__init__(f"unknown scenario '{name}' (shipped: {', '.join(known)})")


class ConfigError(AircraftError):
    """A TOML file (scenario, aircraft or airport data) is malformed or out of range.

    The message names the file, the key and, where known, the line.
    """


class InitialConditionError(AircraftError):
    """The initial condition cannot be flown (below ground, no airspeed, ...)."""


class TrimFailure(InitialConditionError):
    """The flight model could not be trimmed at the requested initial condition."""


class FlightDiverged(AircraftError):
    """A frame held a non-finite or physically absurd value; the flight was stopped.

    Attributes:
        t: Simulation time of the offending frame in [s].
        signal: Name of the offending field of the sample.
        value: The offending value (in the field's SI unit).
    """

    def __init__(self, t: float, signal: str, value: float, reason: str):
        self.t = t
        self.signal = signal
        self.value = value
        self.reason = reason
        super().__init__(f"flight diverged at t={t:.3f} s: {signal} = {value:.6g} ({reason})")


class RecordingError(AircraftError):
    """A run database or a CSV input is missing, malformed or not a robocue recording."""


class OutputError(AircraftError):
    """An output path cannot be written whole: not a regular file or directory, in a place that
    does not exist or is not writable, or one of the command's own inputs."""
