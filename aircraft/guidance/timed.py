"""Timed targets: attitude, load factor, heading, speed or open-loop inputs for a duration."""

from __future__ import annotations

from dataclasses import dataclass

from aircraft.guidance.base import DEG, Phase, Slew
from aircraft.units import FT, KT


@dataclass
class TimedPhase(Phase):
    """Timed targets for ``duration_s``.

    Vertical (first given wins): ``elevator`` open-loop, ``nz`` load factor [g],
    ``pitch_deg``, ``climb_fpm``, ``altitude_ft`` above the runway end; default: hold the
    height the phase starts at. Lateral: ``aileron`` open-loop, ``bank_deg``,
    ``heading_deg`` true; default: hold the heading. Speed: ``throttle`` or ``airspeed_kt``;
    default: hold the airspeed. ``rudder`` open-loop overrides the turn coordination.
    Targets are reached at ``pitch_rate_dps``, ``bank_rate_dps`` and ``nz_rate`` [g/s].
    """

    duration_s: float = 10.0
    elevator: float | None = None
    nz: float | None = None
    pitch_deg: float | None = None
    climb_fpm: float | None = None
    altitude_ft: float | None = None
    aileron: float | None = None
    bank_deg: float | None = None
    heading_deg: float | None = None
    rudder: float | None = None
    throttle: float | None = None
    airspeed_kt: float | None = None
    pitch_rate_dps: float = 5.0
    bank_rate_dps: float = 10.0
    nz_rate: float = 1.0
    max_bank_deg: float = 60.0

    def begin(self, ctx, s, last):
        super().begin(ctx, s, last)
        self._height = ctx.height(s)
        self._heading = s.psi
        self._speed = s.airspeed
        self._pitch = Slew(s.theta, self.pitch_rate_dps * DEG)
        self._bank = Slew(s.phi, self.bank_rate_dps * DEG)
        self._nz = Slew(s.nz, self.nz_rate)

    def _elevator(self, ctx, s) -> float:
        ap = ctx.autopilot
        if self.elevator is not None:
            return self.elevator
        if self.nz is not None:
            return ap.elevator_for_nz(s, self._nz.toward(self.nz, ctx.dt))
        if self.pitch_deg is not None:
            theta_cmd = self.pitch_deg * DEG
        else:
            if self.climb_fpm is not None:
                climb_cmd = self.climb_fpm * FT / 60
            else:
                height = self._height if self.altitude_ft is None else self.altitude_ft * FT
                climb_cmd = ap.climb_for_altitude(height - ctx.height(s), 10.0, 10.0)
            theta_cmd = ap.pitch_for_climb(s, climb_cmd, lo=-30 * DEG, hi=30 * DEG)
        return ap.elevator_for_pitch(s, self._pitch.toward(theta_cmd, ctx.dt))

    def _aileron(self, ctx, s) -> float:
        ap = ctx.autopilot
        if self.aileron is not None:
            return self.aileron
        if self.bank_deg is not None:
            bank = self.bank_deg * DEG
        else:
            heading = self._heading if self.heading_deg is None else self.heading_deg * DEG
            bank = ap.bank_for_heading(s, heading, self.max_bank_deg * DEG)
        return ap.aileron_for_bank(s, self._bank.toward(bank, ctx.dt))

    def command(self, ctx, s):
        ap = ctx.autopilot
        if self.throttle is not None:
            throttle = self.throttle
        else:
            speed = self._speed if self.airspeed_kt is None else self.airspeed_kt * KT
            throttle = ap.throttle_for_speed(s, speed)
        rudder = self.rudder if self.rudder is not None else ap.rudder_for_coordination(s)
        return self.controls(ctx, elevator=self._elevator(ctx, s), aileron=self._aileron(ctx, s),
                             rudder=rudder, throttle=ctx.throttle(throttle))

    def finished(self, ctx, s):
        return self.elapsed(s) >= self.duration_s
