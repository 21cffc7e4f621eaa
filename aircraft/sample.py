"""The value passed from the flight model to the motion pipeline, once per 60 Hz frame.

Conventions (stated once, here):

- Body axes as in JSBSim: x forward, y right, z down.
- Specific force ``fx, fy, fz`` is measured at the pilot's eye point, gravity excluded, in
  [m/s²]; it includes the lever-arm terms of the rotation. In level flight it reads
  (0, 0, -9.81): the seat pushes the pilot up, along -z.
- Body rates ``p, q, r`` in [rad/s] and their derivatives ``pdot, qdot, rdot`` in [rad/s²],
  right-handed about x, y, z.
- Euler angles ZYX: ``psi`` true heading, ``theta`` pitch (nose up positive), ``phi`` roll
  (right wing down positive), in [rad].
- ``lat`` geodetic latitude and ``lon`` longitude in [rad]; ``alt_msl`` above mean sea level
  and ``alt_agl`` above the terrain in [m]; ``climb_rate`` positive up in [m/s].
- ``airspeed`` calibrated airspeed and ``groundspeed`` in [m/s]; ``mach`` dimensionless.
- ``nz`` load factor at the centre of gravity, positive up, 1 in level flight.
"""

from __future__ import annotations

import dataclasses
import enum
from dataclasses import dataclass

import numpy as np


class FlightPhase(enum.Enum):
    """Coarse phase of flight, used to separate ground and air behaviour downstream."""

    GROUND = "ground"  # on the ground, slow (parked, taxiing)
    TAKEOFF = "takeoff"  # take-off roll and initial climb below 400 ft AGL
    CLIMB = "climb"
    CRUISE = "cruise"
    DESCENT = "descent"
    APPROACH = "approach"  # descending below 1000 ft AGL
    LANDING = "landing"  # flare, touchdown and roll-out


@dataclass(frozen=True, slots=True)
class AircraftSample:
    """State of the aircraft at one 60 Hz frame, in SI units (see the module docstring)."""

    t: float
    fx: float
    fy: float
    fz: float
    p: float
    q: float
    r: float
    pdot: float
    qdot: float
    rdot: float
    phi: float
    theta: float
    psi: float
    lat: float
    lon: float
    alt_msl: float
    alt_agl: float
    climb_rate: float
    airspeed: float
    groundspeed: float
    mach: float
    nz: float
    wow: bool
    phase: FlightPhase

    @property
    def specific_force(self) -> np.ndarray:
        """Specific force at the pilot's eye point in body axes [m/s²], shape (3,)."""
        return np.array((self.fx, self.fy, self.fz))

    @property
    def body_rates(self) -> np.ndarray:
        """Body rates (p, q, r) [rad/s], shape (3,)."""
        return np.array((self.p, self.q, self.r))

    @property
    def angular_acceleration(self) -> np.ndarray:
        """Body angular accelerations (ṗ, q̇, ṙ) [rad/s²], shape (3,)."""
        return np.array((self.pdot, self.qdot, self.rdot))

    @property
    def euler(self) -> np.ndarray:
        """Euler angles (φ, θ, ψ) [rad], shape (3,)."""
        return np.array((self.phi, self.theta, self.psi))


SAMPLE_FIELDS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(AircraftSample))
"""Field names in declaration order: the column order of recordings and of the CSV layout."""

NUMERIC_FIELDS: tuple[str, ...] = tuple(
    name for name in SAMPLE_FIELDS if name not in ("wow", "phase")
)
"""Fields that hold a float in SI units."""
