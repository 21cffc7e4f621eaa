"""Path following: straight legs through waypoints, turns led, heights along each leg."""

from __future__ import annotations

import math
from dataclasses import dataclass

from aircraft.autopilot import clamp, wrap_angle
from aircraft.guidance.base import DEG, Phase, Slew
from aircraft.sample import AircraftSample
from aircraft.units import FT, G0, KT


@dataclass(frozen=True, slots=True)
class Waypoint:
    """A point of a path in the runway frame: x along, y right [m]; height above the
    runway end [m]."""

    x: float
    y: float
    height: float


@dataclass
class LegsPhase(Phase):
    """Flies straight legs through ``waypoints`` at ``speed_kt``, banking at most
    ``max_bank_deg`` in the turns; the height changes linearly along each leg. With
    ``join_final`` the turn at the last waypoint onto the runway course is led like the
    others, so that the next phase (the approach) starts established on the centre line."""

    waypoints: tuple[Waypoint, ...] = ()
    speed_kt: float = 90.0
    max_bank_deg: float = 25.0
    max_climb_fpm: float = 700.0
    max_sink_fpm: float = 700.0
    join_final: bool = False

    def begin(self, ctx, s, last):
        super().begin(ctx, s, last)
        x, y = ctx.position(s)
        self._from = Waypoint(x, y, ctx.height(s))
        self._index = 0
        self._done = False
        self._bank = Slew(s.phi, 8.0 * DEG)
        self._speed = Slew(s.airspeed, 1.0)
        self._pitch = Slew(s.theta, 3.0 * DEG)

    def _leg_geometry(self, s: AircraftSample, x: float, y: float):
        """(start, end, along, right, length) of the active leg, switching legs when the
        turn toward the next one must begin; None once the last waypoint is passed."""
        while self._index < len(self.waypoints):
            a = self._from if self._index == 0 else self.waypoints[self._index - 1]
            b = self.waypoints[self._index]
            length = math.hypot(b.x - a.x, b.y - a.y) or 1.0
            cx, cy = (b.x - a.x) / length, (b.y - a.y) / length
            along = (x - a.x) * cx + (y - a.y) * cy
            right = -(x - a.x) * cy + (y - a.y) * cx
            next_course = None
            if self._index + 1 < len(self.waypoints):
                c = self.waypoints[self._index + 1]
                next_course = math.atan2(c.y - b.y, c.x - b.x)
            elif self.join_final:
                next_course = 0.0
            lead = 0.0
            if next_course is not None:
                turn = abs(wrap_angle(next_course - math.atan2(cy, cx)))
                radius = max(s.groundspeed, 20.0) ** 2 / (G0 * math.tan(self.max_bank_deg * DEG))
                lead = radius * math.tan(min(turn, 2.6) / 2)
            if along < length - lead:
                return a, b, along, right, length
            self._index += 1
        return None

    def command(self, ctx, s):
        ap = ctx.autopilot
        x, y = ctx.position(s)
        geometry = self._leg_geometry(s, x, y)
        if geometry is None:
            self._done = True
            return self._last
        a, b, along, right, length = geometry
        leg_course = math.atan2(b.y - a.y, b.x - a.x)
        heading = ctx.runway.course + leg_course - clamp(math.atan2(right, 400.0),
                                                         -35 * DEG, 35 * DEG)
        max_bank = self.max_bank_deg * DEG
        bank = self._bank.toward(ap.bank_for_heading(s, heading, max_bank), ctx.dt)
        height_cmd = a.height + (b.height - a.height) * clamp(along / length, 0.0, 1.0)
        climb_cmd = ap.climb_for_altitude(height_cmd - ctx.height(s),
                                          self.max_climb_fpm * FT / 60,
                                          self.max_sink_fpm * FT / 60)
        speed_cmd = self._speed.toward(self.speed_kt * KT, ctx.dt)
        throttle = ap.throttle_for_speed(s, speed_cmd)
        if throttle >= 1.0 and s.airspeed < speed_cmd - 3.0:
            # Not enough power to climb and hold the speed: trade climb for speed.
            climb_cmd = min(climb_cmd, s.climb_rate - 0.3 * (speed_cmd - 3.0 - s.airspeed))
        theta_cmd = self._pitch.toward(ap.pitch_for_climb(s, climb_cmd), ctx.dt)
        return self.airborne(ctx, s, theta_cmd, bank, throttle)

    def finished(self, ctx, s):
        return self._done
