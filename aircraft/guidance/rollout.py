"""Roll-out after touchdown: brakes and centre line until the aircraft stops."""

from __future__ import annotations

from dataclasses import dataclass

from aircraft.guidance.base import Phase, ground_steering
from aircraft.units import KT


@dataclass
class RolloutPhase(Phase):
    """After touchdown: idle, nose wheel down, brakes ``brakes`` (0..1) applied after
    ``brake_after_s``, steering on the centre line; finished below ``stop_kt``."""

    brakes: float = 0.6
    brake_after_s: float = 2.0
    stop_kt: float = 1.0

    def command(self, ctx, s):
        steer, rudder = ground_steering(ctx, s)
        braking = self.brakes if self.elapsed(s) >= self.brake_after_s else 0.0
        return self.controls(ctx, elevator=0.0, aileron=0.0, rudder=rudder, steer=steer,
                             throttle=ctx.throttle(0.0), brakes=braking)

    def finished(self, ctx, s):
        return s.wow and s.groundspeed < self.stop_kt * KT
