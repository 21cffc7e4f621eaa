"""Autopilot loops written in Python: pitch, bank, turn coordination, speed, climb, load factor.

Each loop is a small controller with its own state, reset bumplessly when a guidance phase
starts. Sign conventions follow :class:`aircraft.flight_model.Controls` (elevator + nose
down, aileron + roll right, rudder + yaw left) and :mod:`aircraft.sample` (pitch up,
right wing down, climb positive).
"""

from __future__ import annotations

import math

from aircraft.catalog import Gains
from aircraft.sample import AircraftSample


def clamp(value: float, lo: float, hi: float) -> float:
    return lo if value < lo else hi if value > hi else value


def wrap_angle(angle: float) -> float:
    """Angle wrapped to (-π, π] [rad]."""
    return math.atan2(math.sin(angle), math.cos(angle))


class Integrator:
    """A clamped integral of an error signal (anti-windup by saturation)."""

    def __init__(self, dt: float, limit: float):
        """dt: step [s]; limit: bound on the integral, in error units · s."""
        self.dt = dt
        self.limit = limit
        self.value = 0.0

    def add(self, error: float) -> float:
        self.value = clamp(self.value + error * self.dt, -self.limit, self.limit)
        return self.value


class Autopilot:
    """The inner loops shared by every guidance phase.

    gains: the aircraft's loop gains. dt: frame period [s].
    """

    def __init__(self, gains: Gains, dt: float):
        self.gains = gains
        self.dt = dt
        self._pitch_i = Integrator(dt, 2.0)
        self._yaw_i = Integrator(dt, 20.0)
        self._throttle_i = Integrator(dt, 200.0)
        self._climb_i = Integrator(dt, 2.0)
        self._nz_i = Integrator(dt, 5.0)
        self._speed_i = Integrator(dt, 200.0)
        self._roll_i = Integrator(dt, 1.0)
        self._pitch_base = 0.0
        self._throttle_base = 0.0
        self._elevator_base = 0.0

    def reset(self, sample: AircraftSample, elevator: float, throttle: float) -> None:
        """Bumpless transfer: the loops continue from the current state and controls."""
        self._elevator_base = elevator
        self._throttle_base = throttle
        self._pitch_base = sample.theta
        for integrator in (self._pitch_i, self._yaw_i, self._throttle_i, self._climb_i,
                           self._nz_i, self._speed_i, self._roll_i):
            integrator.value = 0.0

    def elevator_for_pitch(self, s: AircraftSample, theta_cmd: float) -> float:
        """Elevator that drives the pitch attitude to ``theta_cmd`` [rad]."""
        g = self.gains
        error = theta_cmd - s.theta
        out = self._elevator_base - (g.pitch_kp * error + g.pitch_ki * self._pitch_i.add(error)
                                     - g.pitch_kd * s.q)
        return clamp(out, -1.0, 1.0)

    def elevator_for_nz(self, s: AircraftSample, nz_cmd: float) -> float:
        """Elevator that drives the load factor to ``nz_cmd`` [g]."""
        g = self.gains
        error = nz_cmd - s.nz
        out = self._elevator_base - (g.nz_kp * error + g.nz_ki * self._nz_i.add(error)
                                     - g.pitch_kd * s.q)
        return clamp(out, -1.0, 1.0)

    def pitch_for_climb(self, s: AircraftSample, climb_cmd: float,
                        lo: float = math.radians(-10), hi: float = math.radians(15)) -> float:
        """Pitch attitude [rad] that gives the climb rate ``climb_cmd`` [m/s]."""
        g = self.gains
        # Normalised by the airspeed, the error is a flight-path angle [rad], so one set of
        # gains suits a light aircraft at 40 m/s and a jet at 180 m/s.
        error = (climb_cmd - s.climb_rate) / max(s.airspeed, 20.0)
        theta = self._pitch_base + g.climb_kp * error + g.climb_ki * self._climb_i.add(error)
        return clamp(theta, lo, hi)

    def pitch_for_speed(self, s: AircraftSample, speed_cmd: float,
                        lo: float = math.radians(-5), hi: float = math.radians(15)) -> float:
        """Pitch attitude [rad] that holds airspeed ``speed_cmd`` [m/s] at fixed power."""
        g = self.gains
        error = s.airspeed - speed_cmd
        theta = self._pitch_base + g.speed_kp * error + g.speed_ki * self._speed_i.add(error)
        return clamp(theta, lo, hi)

    def aileron_for_bank(self, s: AircraftSample, phi_cmd: float) -> float:
        """Aileron that drives the bank angle to ``phi_cmd`` [rad]."""
        g = self.gains
        error = phi_cmd - s.phi
        return clamp(g.roll_kp * error + g.roll_ki * self._roll_i.add(error) - g.roll_kd * s.p,
                     -1.0, 1.0)

    def rudder_for_coordination(self, s: AircraftSample) -> float:
        """Rudder that cancels the lateral specific force (a coordinated, slip-free flight)."""
        g = self.gains
        return clamp(g.yaw_kp * s.fy + g.yaw_ki * self._yaw_i.add(s.fy), -1.0, 1.0)

    def throttle_for_speed(self, s: AircraftSample, speed_cmd: float) -> float:
        """Throttle (0 .. 1) that holds airspeed ``speed_cmd`` [m/s]."""
        g = self.gains
        error = speed_cmd - s.airspeed
        out = self._throttle_base + g.throttle_kp * error + g.throttle_ki * self._throttle_i.add(error)
        if out > 1.0 or out < 0.0:
            # Anti-windup: stop integrating while the throttle is saturated.
            self._throttle_i.value -= error * self.dt
        return clamp(out, 0.0, 1.0)

    @staticmethod
    def bank_for_heading(s: AircraftSample, heading_cmd: float, max_bank: float,
                         gain: float = 1.5) -> float:
        """Bank angle [rad] that turns toward ``heading_cmd`` [rad], at most ``max_bank``."""
        return clamp(gain * wrap_angle(heading_cmd - s.psi), -max_bank, max_bank)

    @staticmethod
    def climb_for_altitude(altitude_error: float, max_climb: float, max_sink: float,
                           gain: float = 0.15) -> float:
        """Climb rate [m/s] that closes ``altitude_error`` [m] (positive: too low)."""
        return clamp(gain * altitude_error, -max_sink, max_climb)
