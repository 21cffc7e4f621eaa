"""The seam between the aircraft side and everything downstream: an abstract flight model.

A flight model advances in frames of exactly 1/60 s and returns one
:class:`~aircraft.sample.AircraftSample` per frame. :class:`~aircraft.jsbsim_model.JSBSimFlightModel`
is the real one; :class:`~aircraft.mock_model.MockFlightModel` replays scripted specific
force and rates so that cueing and robot code can be tested without JSBSim.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass

from aircraft.sample import AircraftSample

FRAME_RATE = 60
"""Frames per second delivered by every flight model [Hz]."""
FRAME_DT = 1.0 / FRAME_RATE
"""Frame period [s]."""


def _unit(name: str, value: float, lo: float = -1.0, hi: float = 1.0) -> None:
    if not lo <= value <= hi:
        raise ValueError(f"{name} = {value} is outside [{lo}, {hi}]")


@dataclass(frozen=True, slots=True)
class Controls:
    """Pilot controls for one frame, normalised.

    elevator: + nose down (push), -1 .. 1. aileron: + roll right, -1 .. 1.
    rudder: + yaw left, -1 .. 1. steer: nose-wheel steering, + turn right, -1 .. 1.
    throttle: one value per engine, 0 idle .. 1 full. flaps: 0 up .. 1 full.
    gear_down: landing gear command. brakes: wheel brakes 0 .. 1 (both sides).
    """

    elevator: float = 0.0
    aileron: float = 0.0
    rudder: float = 0.0
    steer: float = 0.0
    throttle: tuple[float, ...] = (0.0,)
    flaps: float = 0.0
    gear_down: bool = True
    brakes: float = 0.0

    def __post_init__(self) -> None:
        for name in ("elevator", "aileron", "rudder", "steer"):
            _unit(name, getattr(self, name))
        for value in self.throttle:
            _unit("throttle", value, 0.0, 1.0)
        _unit("flaps", self.flaps, 0.0, 1.0)
        _unit("brakes", self.brakes, 0.0, 1.0)


@dataclass(frozen=True, slots=True)
class InitialCondition:
    """Where and how a flight starts.

    lat, lon: geodetic position [rad]. terrain_msl: terrain elevation there [m].
    alt_agl: height above the terrain [m] (ignored for a ground start).
    heading: true heading [rad]. airspeed: calibrated airspeed [m/s] (0 on the ground).
    climb_angle: flight-path angle of the trim [rad]. ground: start on the runway, at rest.
    flaps, gear_down: configuration at the start.
    """

    lat: float
    lon: float
    terrain_msl: float
    heading: float
    alt_agl: float = 0.0
    airspeed: float = 0.0
    climb_angle: float = 0.0
    ground: bool = True
    flaps: float = 0.0
    gear_down: bool = True
    engines_running: bool = True


@dataclass(frozen=True, slots=True)
class EngineFailure:
    """Stops one engine. index: engine number from 0."""

    index: int = 0


class FlightModel(abc.ABC):
    """A flight model that yields one :class:`AircraftSample` per 1/60 s frame."""

    @property
    @abc.abstractmethod
    def engines(self) -> int:
        """Number of engines (length of ``Controls.throttle``)."""

    @abc.abstractmethod
    def start(self, initial: InitialCondition) -> AircraftSample:
        """Places the aircraft at ``initial``, trimmed, and returns the sample at t = 0."""

    @abc.abstractmethod
    def step(self, controls: Controls) -> AircraftSample:
        """Applies ``controls`` and advances one frame (1/60 s)."""

    @abc.abstractmethod
    def fail_engine(self, failure: EngineFailure) -> None:
        """Stops an engine now; it stays stopped for the rest of the flight."""

    def trim_controls(self) -> Controls:
        """Controls that hold the state reached by :meth:`start` (neutral unless trimmed)."""
        return Controls(throttle=(0.0,) * self.engines)

    def close(self) -> None:  # noqa: B027 - a no-op is the right default
        """Releases the model's resources."""

    def __enter__(self) -> "FlightModel":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
