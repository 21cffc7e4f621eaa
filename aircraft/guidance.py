"""Guidance phases: what the autopilot flies, phase after phase, during a scenario.

A scenario is a list of phases; each phase turns the current sample into the controls of the
next frame and says when it is finished. Phases work in the runway frame of
:mod:`aircraft.runway` (x along the runway, y right of it, heights in [m]).

- :class:`TakeoffPhase`: roll on the centre line, rotate, climb out at a set speed.
- :class:`LegsPhase`: fly a path through waypoints, heights interpolated along each leg.
- :class:`ApproachPhase`: centre line and glide path to an aim point, flare, touchdown.
- :class:`RolloutPhase`: brakes and centre line until the aircraft stops.
- :class:`TimedPhase`: timed targets (pitch, load factor, bank, heading, speed, open-loop
  control inputs, configuration changes) for a set duration.
"""

from __future__ import annotations

import abc
import math
from dataclasses import dataclass, field

from aircraft.autopilot import G0, Autopilot, clamp, wrap_angle
from aircraft.catalog import AircraftProfile
from aircraft.flight_model import Controls, EngineFailure
from aircraft.runway import Runway
from aircraft.sample import AircraftSample

_DEG = math.pi / 180.0
_KT = 1852.0 / 3600.0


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
        if self.fail_at_kt is None or s.airspeed >= self.fail_at_kt * _KT:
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
        values.setdefault("flaps", self._flaps)
        values.setdefault("gear_down", self._gear)
        return Controls(**values)


def _centreline_heading(ctx: GuidanceContext, s: AircraftSample, gain_m: float = 150.0,
                        max_cut: float = 30 * _DEG) -> float:
    """True heading [rad] that converges on the runway centre line (or its extension)."""
    _, y = ctx.position(s)
    return ctx.runway.course - clamp(math.atan2(y, gain_m), -max_cut, max_cut)


def _ground_steering(ctx: GuidanceContext, s: AircraftSample) -> tuple[float, float]:
    """(steer, rudder) that keep a rolling aircraft on the centre line."""
    error = wrap_angle(_centreline_heading(ctx, s, gain_m=60.0) - s.psi)
    k = ctx.profile.gains.steer_kp
    return clamp(k * error, -1.0, 1.0), clamp(-k * error, -1.0, 1.0)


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
        self._pitch = Slew(s.theta, 3.0 * _DEG)
        self._rotating = False
        self._climb_started = False

    def command(self, ctx, s):
        ap = ctx.autopilot
        if s.airspeed >= self.rotate_kt * _KT:
            self._rotating = True
        if s.wow and not self._rotating:
            steer, rudder = _ground_steering(ctx, s)
            return self.controls(ctx, elevator=0.0, aileron=ap.aileron_for_bank(s, 0.0),
                                 rudder=rudder, steer=steer, throttle=ctx.throttle(1.0))
        if s.wow or ctx.wheel_height(s) < 10.0:
            theta_cmd = self._pitch.toward(self.rotate_pitch_deg * _DEG, ctx.dt)
        else:
            if not self._climb_started:
                # Bumpless hand-over from the rotation to the climb at fixed power.
                ap.reset(s, self._last.elevator, 1.0)
                self._climb_started = True
            theta_cmd = ap.pitch_for_speed(s, self.climb_kt * _KT, hi=self.max_pitch_deg * _DEG)
            theta_cmd = self._pitch.toward(theta_cmd, ctx.dt)
        if s.wow:
            steer, rudder = _ground_steering(ctx, s)
            aileron = ap.aileron_for_bank(s, 0.0)
        else:
            steer = 0.0
            heading = _centreline_heading(ctx, s)
            aileron = ap.aileron_for_bank(s, ap.bank_for_heading(s, heading, 15 * _DEG))
            rudder = ap.rudder_for_coordination(s)
        return self.controls(ctx, elevator=ap.elevator_for_pitch(s, theta_cmd), aileron=aileron,
                             rudder=rudder, steer=steer, throttle=ctx.throttle(1.0))

    def finished(self, ctx, s):
        return not s.wow and ctx.wheel_height(s) >= self.until_agl_ft * 0.3048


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
        self._bank = Slew(s.phi, 8.0 * _DEG)
        self._speed = Slew(s.airspeed, 1.0)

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
                radius = max(s.groundspeed, 20.0) ** 2 / (G0 * math.tan(self.max_bank_deg * _DEG))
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
                                                         -35 * _DEG, 35 * _DEG)
        max_bank = self.max_bank_deg * _DEG
        bank = self._bank.toward(ap.bank_for_heading(s, heading, max_bank), ctx.dt)
        height_cmd = a.height + (b.height - a.height) * clamp(along / length, 0.0, 1.0)
        climb_cmd = ap.climb_for_altitude(height_cmd - ctx.height(s),
                                          self.max_climb_fpm * 0.3048 / 60,
                                          self.max_sink_fpm * 0.3048 / 60)
        speed_cmd = self._speed.toward(self.speed_kt * _KT, ctx.dt)
        throttle = ap.throttle_for_speed(s, speed_cmd)
        if throttle >= 1.0 and s.airspeed < speed_cmd - 3.0:
            # Not enough power to climb and hold the speed: trade climb for speed.
            climb_cmd = min(climb_cmd, s.climb_rate - 0.3 * (speed_cmd - 3.0 - s.airspeed))
        theta_cmd = ap.pitch_for_climb(s, climb_cmd)
        return self.controls(ctx, elevator=ap.elevator_for_pitch(s, theta_cmd),
                             aileron=ap.aileron_for_bank(s, bank),
                             rudder=ap.rudder_for_coordination(s),
                             throttle=ctx.throttle(throttle))

    def finished(self, ctx, s):
        return self._done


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
        self._bank = Slew(s.phi, 8.0 * _DEG)
        self._speed = Slew(s.airspeed, 1.0)
        self._pitch = Slew(s.theta, 6.0 * _DEG)
        self._flaring = False
        self._throttle = last.throttle[0] if last.throttle else 0.0

    def command(self, ctx, s):
        ap = ctx.autopilot
        x, _ = ctx.position(s)
        heading = _centreline_heading(ctx, s, gain_m=300.0)
        bank_limit = self.max_bank_deg * _DEG if not self._flaring else 5 * _DEG
        bank = self._bank.toward(ap.bank_for_heading(s, heading, bank_limit), ctx.dt)
        wheels = ctx.wheel_height(s)
        flare_height = self.flare_ft * 0.3048
        if wheels < flare_height and not self._flaring:
            self._flaring = True
            self._entry_sink = max(-s.climb_rate, 0.5)
            self._entry_pitch = s.theta
        if self._flaring:
            touchdown = self.touchdown_fpm * 0.3048 / 60
            fraction = clamp(wheels / flare_height, 0.0, 1.0)
            climb_cmd = -(touchdown + (self._entry_sink - touchdown) * fraction)
            self._throttle = max(0.0, self._throttle - 0.5 * ctx.dt)
            throttle = self._throttle
            program = self._entry_pitch + (self.flare_pitch_deg * _DEG - self._entry_pitch) * (
                1.0 - fraction)
            theta_cmd = clamp(program + self.flare_gain * (climb_cmd - s.climb_rate),
                              -5 * _DEG, 12 * _DEG)
        else:
            aim = ctx.runway.displaced_threshold + self.aim_m
            glide = math.tan(self.glide_deg * _DEG)
            path_height = (aim - x) * glide + ctx.profile.gear_height
            climb_cmd = -s.groundspeed * glide + ap.climb_for_altitude(
                path_height - ctx.height(s), 1.5, 1.5, gain=0.2)
            throttle = ap.throttle_for_speed(s, self._speed.toward(self.speed_kt * _KT, ctx.dt))
            self._throttle = throttle
            theta_cmd = ap.pitch_for_climb(s, climb_cmd, hi=12 * _DEG)
        theta_cmd = self._pitch.toward(theta_cmd, ctx.dt)
        return self.controls(ctx, elevator=ap.elevator_for_pitch(s, theta_cmd),
                             aileron=ap.aileron_for_bank(s, bank),
                             rudder=ap.rudder_for_coordination(s),
                             throttle=ctx.throttle(throttle))

    def finished(self, ctx, s):
        return s.wow


@dataclass
class RolloutPhase(Phase):
    """After touchdown: idle, nose wheel down, brakes ``brakes`` (0..1) applied after
    ``brake_after_s``, steering on the centre line; finished below ``stop_kt``."""

    brakes: float = 0.6
    brake_after_s: float = 2.0
    stop_kt: float = 1.0

    def command(self, ctx, s):
        steer, rudder = _ground_steering(ctx, s)
        braking = self.brakes if self.elapsed(s) >= self.brake_after_s else 0.0
        return self.controls(ctx, elevator=0.0, aileron=0.0, rudder=rudder, steer=steer,
                             throttle=ctx.throttle(0.0), brakes=braking)

    def finished(self, ctx, s):
        return s.wow and s.groundspeed < self.stop_kt * _KT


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
        self._pitch = Slew(s.theta, self.pitch_rate_dps * _DEG)
        self._bank = Slew(s.phi, self.bank_rate_dps * _DEG)
        self._nz = Slew(s.nz, self.nz_rate)

    def _elevator(self, ctx, s) -> float:
        ap = ctx.autopilot
        if self.elevator is not None:
            return self.elevator
        if self.nz is not None:
            return ap.elevator_for_nz(s, self._nz.toward(self.nz, ctx.dt))
        if self.pitch_deg is not None:
            theta_cmd = self.pitch_deg * _DEG
        else:
            if self.climb_fpm is not None:
                climb_cmd = self.climb_fpm * 0.3048 / 60
            else:
                height = self._height if self.altitude_ft is None else self.altitude_ft * 0.3048
                climb_cmd = ap.climb_for_altitude(height - ctx.height(s), 10.0, 10.0)
            theta_cmd = ap.pitch_for_climb(s, climb_cmd, lo=-30 * _DEG, hi=30 * _DEG)
        return ap.elevator_for_pitch(s, self._pitch.toward(theta_cmd, ctx.dt))

    def _aileron(self, ctx, s) -> float:
        ap = ctx.autopilot
        if self.aileron is not None:
            return self.aileron
        if self.bank_deg is not None:
            bank = self.bank_deg * _DEG
        else:
            heading = self._heading if self.heading_deg is None else self.heading_deg * _DEG
            bank = ap.bank_for_heading(s, heading, self.max_bank_deg * _DEG)
        return ap.aileron_for_bank(s, self._bank.toward(bank, ctx.dt))

    def command(self, ctx, s):
        ap = ctx.autopilot
        if self.throttle is not None:
            throttle = self.throttle
        else:
            speed = self._speed if self.airspeed_kt is None else self.airspeed_kt * _KT
            throttle = ap.throttle_for_speed(s, speed)
        rudder = self.rudder if self.rudder is not None else ap.rudder_for_coordination(s)
        return self.controls(ctx, elevator=self._elevator(ctx, s), aileron=self._aileron(ctx, s),
                             rudder=rudder, throttle=ctx.throttle(throttle))

    def finished(self, ctx, s):
        return self.elapsed(s) >= self.duration_s


class Guidance:
    """Runs the phases of a scenario in order; ``done`` once the last one has finished."""

    def __init__(self, ctx: GuidanceContext, phases: list[Phase]):
        self.ctx = ctx
        self.phases = phases
        self._index = -1
        self._controls: Controls | None = None
        self.log: list[tuple[float, str]] = []
        """(time [s], phase name) of every phase start."""

    @property
    def done(self) -> bool:
        return self._index >= len(self.phases)

    @property
    def phase(self) -> Phase | None:
        return self.phases[self._index] if 0 <= self._index < len(self.phases) else None

    def start(self, s: AircraftSample, trim: Controls) -> None:
        self._controls = trim
        self._next(s)

    def _next(self, s: AircraftSample) -> None:
        self._index += 1
        if self._index < len(self.phases):
            phase = self.phases[self._index]
            phase.begin(self.ctx, s, self._controls)
            self.log.append((s.t, phase.name))

    def step(self, s: AircraftSample) -> Controls:
        """Controls for the next frame; advances to the next phase when one finishes."""
        while not self.done and self.phases[self._index].finished(self.ctx, s):
            self._next(s)
        if self.done:
            return self._controls
        self._controls = self.phases[self._index].step(self.ctx, s)
        return self._controls
