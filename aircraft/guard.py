"""The input guard: the first layer of the safety chain.

Every sample leaving a flight model passes :meth:`SampleGuard.check`. A non-finite value, or
one no aircraft can physically produce, stops the flight with :class:`FlightDiverged` naming
the time and the signal, before the value reaches any filter or the recording.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from aircraft.errors import FlightDiverged
from aircraft.sample import NUMERIC_FIELDS, AircraftSample
from aircraft.units import G0


@dataclass(frozen=True, slots=True)
class GuardLimits:
    """Bounds beyond which a value is absurd. Units: [m/s²], [rad/s], [rad/s²], [m], [m/s]."""

    specific_force: float = 15.0 * G0
    body_rate: float = 10.0
    angular_acceleration: float = 200.0
    below_terrain: float = 10.0
    airspeed: float = 1200.0


class SampleGuard:
    """Checks each sample against :class:`GuardLimits`; raises on the first violation."""

    def __init__(self, limits: GuardLimits = GuardLimits()):
        self.limits = limits

    def check(self, s: AircraftSample) -> AircraftSample:
        for name in NUMERIC_FIELDS:
            value = getattr(s, name)
            if not math.isfinite(value):
                raise FlightDiverged(s.t if math.isfinite(s.t) else math.nan, name, value,
                                     "not a finite number")
        lim = self.limits
        magnitude = math.sqrt(s.fx * s.fx + s.fy * s.fy + s.fz * s.fz)
        if magnitude > lim.specific_force:
            raise FlightDiverged(s.t, "|f|", magnitude,
                                 f"beyond {lim.specific_force / G0:.0f} g: a crash or a divergence")
        for name in ("p", "q", "r"):
            if abs(getattr(s, name)) > lim.body_rate:
                raise FlightDiverged(s.t, name, getattr(s, name),
                                     f"body rate beyond {lim.body_rate:g} rad/s")
        for name in ("pdot", "qdot", "rdot"):
            if abs(getattr(s, name)) > lim.angular_acceleration:
                raise FlightDiverged(s.t, name, getattr(s, name),
                                     f"angular acceleration beyond {lim.angular_acceleration:g} rad/s²")
        if s.alt_agl < -lim.below_terrain:
            raise FlightDiverged(s.t, "alt_agl", s.alt_agl, "below the terrain: a crash")
        if s.airspeed > lim.airspeed:
            raise FlightDiverged(s.t, "airspeed", s.airspeed, "beyond any aircraft's speed")
        return s
