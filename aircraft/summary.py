"""What a flight did, in the numbers a simulator engineer checks first."""

from __future__ import annotations

from dataclasses import dataclass

from aircraft.runway import Runway
from aircraft.sample import AircraftSample
from aircraft.units import FT


@dataclass(frozen=True, slots=True)
class Touchdown:
    """The first ground contact after being airborne. t [s]; x, y runway frame [m];
    sink_rate [m/s] (positive down) and airspeed [m/s] in the frame before contact."""

    t: float
    x: float
    y: float
    sink_rate: float
    airspeed: float


@dataclass(frozen=True, slots=True)
class FlightSummary:
    """duration [s]; nz_min, nz_max [g]; peak_f: largest |specific force| [m/s²];
    touchdown (None if the flight never landed); stop: final runway-frame position (x, y) [m]
    and final groundspeed [m/s]."""

    frames: int
    duration: float
    nz_min: float
    nz_max: float
    peak_f: float
    touchdown: Touchdown | None
    stop_x: float
    stop_y: float
    final_groundspeed: float

    def lines(self, runway: Runway) -> list[str]:
        """Human-readable summary lines."""
        out = [
            f"frames           {self.frames} ({self.duration:.1f} s, {self.duration / 60:.1f} min)",
            f"load factor      {self.nz_min:.2f} .. {self.nz_max:.2f} g",
            f"peak |f|         {self.peak_f:.2f} m/s²",
        ]
        if self.touchdown is not None:
            td = self.touchdown
            where = "on" if runway.contains(td.x, td.y) else "OFF"
            out.append(f"touchdown        t={td.t:.1f} s, {td.x:.0f} m along {runway.ident}, "
                       f"{td.y:+.1f} m right of centre ({where} the runway), "
                       f"sink {td.sink_rate / FT:.1f} ft/s")
            where = "on" if runway.contains(self.stop_x, self.stop_y) else "OFF"
            out.append(f"stop             {self.stop_x:.0f} m along, {self.stop_y:+.1f} m "
                       f"({where} the runway), {self.final_groundspeed:.2f} m/s")
        return out


def summarise(samples: list[AircraftSample], runway: Runway) -> FlightSummary:
    """Summary of ``samples`` (at least one), positions in the frame of ``runway``."""
    touchdown = None
    airborne = not samples[0].wow
    for prev, s in zip(samples, samples[1:], strict=False):
        if not s.wow:
            airborne = True
        elif airborne and touchdown is None:
            x, y = runway.to_local(s.lat, s.lon)
            touchdown = Touchdown(s.t, x, y, -prev.climb_rate, prev.airspeed)
    last = samples[-1]
    stop_x, stop_y = runway.to_local(last.lat, last.lon)
    return FlightSummary(
        frames=len(samples),
        duration=last.t - samples[0].t,
        nz_min=min(s.nz for s in samples),
        nz_max=max(s.nz for s in samples),
        peak_f=max((s.fx ** 2 + s.fy ** 2 + s.fz ** 2) ** 0.5 for s in samples),
        touchdown=touchdown,
        stop_x=stop_x,
        stop_y=stop_y,
        final_groundspeed=last.groundspeed,
    )
