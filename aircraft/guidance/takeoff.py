"""Take-off: the roll on the centre line, the rotation and the climb-out."""

from __future__ import annotations

from dataclasses import dataclass

from aircraft.guidance.base import DEG, Phase, Slew, centreline_heading, ground_steering
from aircraft.units import FT, KT


@dataclass
class TakeoffPhase(Phase):
    """Full power on the centre line, rotation at ``rotate_kt`` to ``rotate_pitch_deg``,
    climb on the runway course at ``climb_kt`` until ``until_agl_ft``."""

    rotate_kt: float = 55.0
    rotate_pitch_deg: float = 8.0
    climb_kt: float = 75.0
    until_agl_ft: float = 500.0
    max_pitch_deg: float = 15.0

    def begin(self, ctx, s, last):
        super().begin(ctx, s, last)
        self._pitch = Slew(s.theta, 3.0 * DEG)
        self._rotating = False
        self._climb_started = False

    def command(self, ctx, s):
        ap = ctx.autopilot
        if s.airspeed >= self.rotate_kt * KT:
            self._rotating = True
        if s.wow and not self._rotating:
            steer, rudder = ground_steering(ctx, s)
            return self.controls(ctx, elevator=0.0, aileron=ap.aileron_for_bank(s, 0.0),
                                 rudder=rudder, steer=steer, throttle=ctx.throttle(1.0))
        if s.wow or ctx.wheel_height(s) < 10.0:
            theta_cmd = self._pitch.toward(self.rotate_pitch_deg * DEG, ctx.dt)
        else:
            if not self._climb_started:
                # Bumpless hand-over from the rotation to the climb at fixed power.
                ap.reset(s, self._last.elevator, 1.0)
                self._climb_started = True
            theta_cmd = ap.pitch_for_speed(s, self.climb_kt * KT, hi=self.max_pitch_deg * DEG)
            theta_cmd = self._pitch.toward(theta_cmd, ctx.dt)
        if s.wow:
            steer, rudder = ground_steering(ctx, s)
            aileron = ap.aileron_for_bank(s, 0.0)
        else:
            steer = 0.0
            heading = centreline_heading(ctx, s)
            aileron = ap.aileron_for_bank(s, ap.bank_for_heading(s, heading, 15 * DEG))
            rudder = ap.rudder_for_coordination(s)
        return self.controls(ctx, elevator=ap.elevator_for_pitch(s, theta_cmd), aileron=aileron,
                             rudder=rudder, steer=steer, throttle=ctx.throttle(1.0))

    def finished(self, ctx, s):
        return not s.wow and ctx.wheel_height(s) >= self.until_agl_ft * FT
