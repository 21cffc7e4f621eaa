"""Classifies the phase of flight from the aircraft state, frame by frame."""

from __future__ import annotations

import math

from aircraft.sample import FlightPhase
from aircraft.units import FT


class PhaseClassifier:
    """Turns weight-on-wheels, height, speed and climb rate into a :class:`FlightPhase`.

    The climb rate is smoothed with a first-order low-pass (time constant ``tau`` [s]) so
    that a gust or the phugoid does not make the phase flicker.
    """

    def __init__(self, dt: float, tau: float = 2.0, slow_speed: float = 15.0):
        """dt: frame period in [s]; tau: climb-rate smoothing in [s];
        slow_speed: airspeed in [m/s] below which a rolling aircraft counts as taxiing."""
        self._alpha = 1.0 - math.exp(-dt / tau)
        self._slow = slow_speed
        self._climb = 0.0
        self._been_airborne = False

    def reset(self, airborne: bool, climb_rate: float = 0.0) -> None:
        self._been_airborne = airborne
        self._climb = climb_rate

    def classify(self, wow: bool, alt_agl: float, airspeed: float, climb_rate: float) -> FlightPhase:
        """wow: weight on wheels; alt_agl in [m]; airspeed in [m/s]; climb_rate in [m/s]."""
        self._climb += self._alpha * (climb_rate - self._climb)
        if wow:
            if airspeed < self._slow:
                return FlightPhase.GROUND
            return FlightPhase.LANDING if self._been_airborne else FlightPhase.TAKEOFF
        self._been_airborne = True
        if alt_agl < 15.0 and self._climb < -0.3:
            return FlightPhase.LANDING
        if alt_agl < 400 * FT and self._climb > 0.5:
            return FlightPhase.TAKEOFF
        if self._climb > 1.5:
            return FlightPhase.CLIMB
        if self._climb < -1.5:
            return FlightPhase.APPROACH if alt_agl < 1000 * FT else FlightPhase.DESCENT
        return FlightPhase.CRUISE
