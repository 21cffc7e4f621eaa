"""The supported aircraft: which JSBSim model, what it has, how the autopilot flies it.

The data live in ``aircraft/data/aircraft.toml``; this module loads them once into typed
profiles. An aircraft is "supported" when it is listed there, its every property is checked
by the test suite, and the shipped scenarios that use it are flown by the tests.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from aircraft.errors import UnknownAircraft
from aircraft.toml_table import Table, load_toml
from aircraft.units import FT


@dataclass(frozen=True, slots=True)
class Gains:
    """Autopilot loop gains (dimensionless per SI unit of the loop's error).

    pitch_*: elevator per rad of pitch error (kd per rad/s of pitch rate).
    roll_*: aileron per rad of bank error (ki per rad·s, kd per rad/s of roll rate).
    yaw_ki: rudder per (m/s² · s) of lateral specific force (turn coordination).
    throttle_*: throttle per m/s of airspeed error.
    climb_kp: rad of pitch per rad of flight-path error (climb-rate error over airspeed;
        climb_ki per rad·s).
    speed_kp, speed_ki: rad of pitch per m/s of airspeed excess (climb at fixed power).
    nz_kp, nz_ki: elevator per g of load-factor error (and per g·s).
    steer_kp: nose-wheel steering and rudder per rad of heading error on the ground.
    """

    pitch_kp: float
    pitch_ki: float
    pitch_kd: float
    roll_kp: float
    roll_ki: float
    roll_kd: float
    yaw_kp: float
    yaw_ki: float
    throttle_kp: float
    throttle_ki: float
    climb_kp: float
    climb_ki: float
    speed_kp: float
    speed_ki: float
    nz_kp: float
    nz_ki: float
    steer_kp: float


@dataclass(frozen=True, slots=True)
class AircraftProfile:
    """One supported aircraft. gear_height: height of the centre of gravity above the
    ground when the aircraft sits on its wheels [m] (the file gives feet)."""

    name: str
    description: str
    jsbsim_model: str
    engines: int
    piston: bool
    has_flaps: bool
    retractable_gear: bool
    gear_height: float
    gains: Gains



def _load_profile(name: str, table: Table) -> AircraftProfile:
    gains_table = table.table("gains")
    gains = Gains(**{f: gains_table.number(f, -100.0, 100.0) for f in Gains.__slots__})
    gains_table.finish()
    profile = AircraftProfile(
        name=name,
        description=table.string("description"),
        jsbsim_model=table.string("jsbsim_model"),
        engines=table.integer("engines", 1, 8),
        piston=table.boolean("piston"),
        has_flaps=table.boolean("flaps"),
        retractable_gear=table.boolean("retractable_gear"),
        gear_height=table.number("gear_height_ft", 0.0, 30.0) * FT,
        gains=gains,
    )
    table.finish()
    return profile


@functools.cache
def _catalog() -> dict[str, AircraftProfile]:
    path = Path(str(resources.files("aircraft") / "data" / "aircraft.toml"))
    root = load_toml(path)
    return {name: _load_profile(name, root.table(name)) for name in root.keys()}


def supported_aircraft() -> tuple[str, ...]:
    """Names of the supported aircraft, in file order."""
    return tuple(_catalog())


def aircraft_profile(name: str) -> AircraftProfile:
    """The profile of aircraft ``name``; :class:`UnknownAircraft` if it is not supported."""
    try:
        return _catalog()[name]
    except KeyError:
        raise UnknownAircraft(name, supported_aircraft()) from None
