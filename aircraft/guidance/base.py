"""What every guidance phase shares: the context it flies in and the phase protocol.

Phases work in the runway frame of :mod:`aircraft.runway` (x along the runway, y right of
it, heights in [m]) and command through :class:`aircraft.autopilot.Autopilot`.
"""

from __future__ import annotations

import abc
import math
from dataclasses import dataclass, field

from aircraft.autopilot import Autopilot, clamp, wrap_angle
from aircraft.catalog import AircraftProfile
from aircraft.flight_model import Controls, EngineFailure
from aircraft.runway import Runway
from aircraft.sample import AircraftSample
from aircraft.units import KT

DEG = math.pi / 180.0
"""Radians per degree."""

@dataclass
class GuidanceContext:
    """What every phase may use. dt: frame period [s]."""

    runway: Runway
    profile: AircraftProfile
    autopilot: Autopilot
    dt: float
    engines: int
    failures: list[EngineFailure] = field(default_factory=list)

    def position(self, s: AircraftSample) -> tuple[float, float]:
        """Runway-frame position (x, y) [m] of the aircraft."""
        return self.runway.to_local(s.lat, s.lon)

    def height(self, s: AircraftSample) -> float:
        """Height of the centre of gravity above the runway end [m]."""
        return s.alt_msl - self.runway.elevation

    def wheel_height(self, s: AircraftSample) -> float:
        """Height of the wheels above the terrain [m]."""
        return s.alt_agl - self.profile.gear_height

    def throttle(self, value: float) -> tuple[float, ...]:
        return (clamp(value, 0.0, 1.0),) * self.engines


class Slew:
    """A command that moves toward its target at a bounded rate (rate in units per s)."""

    def __init__(self, value: float, rate: float):
        self.value = value
        self.rate = rate

    def toward(self, target: float, dt: float) -> float:
        step = self.rate * dt
        self.value += clamp(target - self.value, -step, step)
        return self.value


@dataclass
class Phase(abc.ABC):
    """One guidance phase. ``name`` labels it in logs; ``flaps`` 0..1 and ``gear_down`` set
    the configuration; ``fail_engine`` stops that engine when the phase starts (or, with
    ``fail_at_kt``, once the airspeed reaches that many knots)."""

    name: str = ""
    flaps: float | None = None
    gear_down: bool | None = None
    fail_engine: int | None = None
    fail_at_kt: float | None = None

    def begin(self, ctx: GuidanceContext, s: AircraftSample, last: Controls) -> None:
        """Called once when the phase takes over; ``last`` are the controls in force."""
        self._flaps = last.flaps if self.flaps is None else self.flaps
        self._gear = last.gear_down if self.gear_down is None else self.gear_down
        self._failed = self.fail_engine is None
        self._t0 = s.t
        ctx.autopilot.reset(s, last.elevator, last.throttle[0] if last.throttle else 0.0)
        self._last = last

    def _events(self, ctx: GuidanceContext, s: AircraftSample) -> None:
        if self._failed:
            return
        if self.fail_at_kt is None or s.airspeed >= self.fail_at_kt * KT:
            ctx.failures.append(EngineFailure(self.fail_engine))
            self._failed = True

    def elapsed(self, s: AircraftSample) -> float:
        return s.t - self._t0

    def step(self, ctx: GuidanceContext, s: AircraftSample) -> Controls:
        self._events(ctx, s)
        controls = self.command(ctx, s)
        self._last = controls
        return controls

    @abc.abstractmethod
    def command(self, ctx: GuidanceContext, s: AircraftSample) -> Controls:
        """Controls for the next frame."""

    @abc.abstractmethod
    def finished(self, ctx: GuidanceContext, s: AircraftSample) -> bool:
        """True once the phase's goal is reached."""

    def controls(self, ctx: GuidanceContext, **values: object) -> Controls:
        """Controls with this phase's flaps and gear unless given."""
        values.setdefault("flaps", self._flaps)
        values.setdefault("gear_down", self._gear)
        return Controls(**values)

    def airborne(self, ctx: GuidanceContext, s: AircraftSample, theta_cmd: float,
                 bank_cmd: float, throttle: float) -> Controls:
        """Controls that fly pitch ``theta_cmd`` and bank ``bank_cmd`` [rad] at ``throttle``,
        the rudder keeping the flight coordinated."""
        ap = ctx.autopilot
        return self.controls(ctx, elevator=ap.elevator_for_pitch(s, theta_cmd),
                             aileron=ap.aileron_for_bank(s, bank_cmd),
                             rudder=ap.rudder_for_coordination(s),
                             throttle=ctx.throttle(throttle))


def centreline_heading(ctx: GuidanceContext, s: AircraftSample, gain_m: float = 150.0,
                        max_cut: float = 30 * DEG) -> float:
    """True heading [rad] that converges on the runway centre line (or its extension)."""
    _, y = ctx.position(s)
    return ctx.runway.course - clamp(math.atan2(y, gain_m), -max_cut, max_cut)


def ground_steering(ctx: GuidanceContext, s: AircraftSample) -> tuple[float, float]:
    """(steer, rudder) that keep a rolling aircraft on the centre line."""
    error = wrap_angle(centreline_heading(ctx, s, gain_m=60.0) - s.psi)
    k = ctx.profile.gains.steer_kp
    return clamp(k * error, -1.0, 1.0), clamp(-k * error, -1.0, 1.0)
