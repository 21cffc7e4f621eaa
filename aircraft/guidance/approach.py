"""Final approach: centre line and glide path, flare and touchdown."""

from __future__ import annotations

import math
from dataclasses import dataclass

from aircraft.autopilot import clamp
from aircraft.guidance.base import DEG, Phase, Slew, centreline_heading
from aircraft.units import FT, KT


@dataclass
class ApproachPhase(Phase):
    """Final approach: the centre line and a ``glide_deg`` glide path to a touchdown aim
    point ``aim_m`` beyond the displaced threshold at ``speed_kt``; below ``flare_ft``
    (wheel height) the power comes off and the commanded sink rate falls linearly with
    height, from the sink rate at flare entry to ``touchdown_fpm`` at the ground, while
    the pitch attitude is raised toward ``flare_pitch_deg`` with a correction of
    ``flare_gain`` rad per m/s of sink-rate error. Finished at touchdown."""

    speed_kt: float = 65.0
    glide_deg: float = 3.0
    aim_m: float = 300.0
    flare_ft: float = 25.0
    touchdown_fpm: float = 90.0
    flare_pitch_deg: float = 5.0
    flare_gain: float = 0.08
    max_bank_deg: float = 20.0

    def begin(self, ctx, s, last):
        super().begin(ctx, s, last)
        self._bank = Slew(s.phi, 8.0 * DEG)
        self._speed = Slew(s.airspeed, 1.0)
        self._pitch = Slew(s.theta, 6.0 * DEG)
        self._flaring = False
        self._throttle = last.throttle[0] if last.throttle else 0.0

    def command(self, ctx, s):
        ap = ctx.autopilot
        x, _ = ctx.position(s)
        heading = centreline_heading(ctx, s, gain_m=300.0)
        bank_limit = self.max_bank_deg * DEG if not self._flaring else 5 * DEG
        bank = self._bank.toward(ap.bank_for_heading(s, heading, bank_limit), ctx.dt)
        wheels = ctx.wheel_height(s)
        flare_height = self.flare_ft * FT
        if wheels < flare_height and not self._flaring:
            self._flaring = True
            self._entry_sink = max(-s.climb_rate, 0.5)
            self._entry_pitch = s.theta
        if self._flaring:
            touchdown = self.touchdown_fpm * FT / 60
            fraction = clamp(wheels / flare_height, 0.0, 1.0)
            climb_cmd = -(touchdown + (self._entry_sink - touchdown) * fraction)
            self._throttle = max(0.0, self._throttle - 0.5 * ctx.dt)
            throttle = self._throttle
            program = self._entry_pitch + (self.flare_pitch_deg * DEG - self._entry_pitch) * (
                1.0 - fraction)
            theta_cmd = clamp(program + self.flare_gain * (climb_cmd - s.climb_rate),
                              -5 * DEG, 12 * DEG)
        else:
            aim = ctx.runway.displaced_threshold + self.aim_m
            glide = math.tan(self.glide_deg * DEG)
            path_height = (aim - x) * glide + ctx.profile.gear_height
            climb_cmd = -s.groundspeed * glide + ap.climb_for_altitude(
                path_height - ctx.height(s), 1.5, 1.5, gain=0.2)
            throttle = ap.throttle_for_speed(s, self._speed.toward(self.speed_kt * KT, ctx.dt))
            self._throttle = throttle
            theta_cmd = ap.pitch_for_climb(s, climb_cmd, hi=12 * DEG)
        return self.airborne(ctx, s, self._pitch.toward(theta_cmd, ctx.dt), bank, throttle)

    def finished(self, ctx, s):
        return s.wow
