"""Runways and the runway frame that scenarios and guidance use.

Runway frame: origin at the runway end (start of the paved surface), x along the runway
course, y to the right of it, heights above the runway end's elevation; all in [m]. A local
tangent plane on the WGS84 ellipsoid is accurate to well under a metre over a traffic circuit.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from aircraft.errors import ConfigError
from aircraft.toml_table import load_toml
from aircraft.units import FT

_WGS84_A = 6378137.0
_WGS84_E2 = 6.69437999014e-3


@dataclass(frozen=True, slots=True)
class Runway:
    """A runway. lat, lon [rad] of its end; elevation [m MSL]; course true [rad];
    length, width and displaced threshold [m]."""

    ident: str
    lat: float
    lon: float
    elevation: float
    course: float
    length: float
    width: float
    displaced_threshold: float

    def _radii(self) -> tuple[float, float]:
        s2 = math.sin(self.lat) ** 2
        meridian = _WGS84_A * (1 - _WGS84_E2) / (1 - _WGS84_E2 * s2) ** 1.5
        normal = _WGS84_A / math.sqrt(1 - _WGS84_E2 * s2)
        return meridian, normal * math.cos(self.lat)

    def to_local(self, lat: float, lon: float) -> tuple[float, float]:
        """Position (x along, y right) [m] in the runway frame of a point at lat, lon [rad]."""
        r_north, r_east = self._radii()
        north = (lat - self.lat) * r_north
        east = (lon - self.lon) * r_east
        c, s = math.cos(self.course), math.sin(self.course)
        return north * c + east * s, -north * s + east * c

    def to_geodetic(self, x: float, y: float) -> tuple[float, float]:
        """lat, lon [rad] of the runway-frame point (x along, y right) [m]."""
        r_north, r_east = self._radii()
        c, s = math.cos(self.course), math.sin(self.course)
        north = x * c - y * s
        east = x * s + y * c
        return self.lat + north / r_north, self.lon + east / r_east

    def contains(self, x: float, y: float) -> bool:
        """True when the runway-frame point lies on the paved runway rectangle."""
        return 0.0 <= x <= self.length and abs(y) <= self.width / 2


@functools.cache
def _runways() -> dict[str, Runway]:
    path = Path(str(resources.files("aircraft") / "data" / "airports.toml"))
    root = load_toml(path)
    found: dict[str, Runway] = {}
    for icao in root.keys():
        airport = root.table(icao)
        airport.string("name")
        runways = airport.table("runways")
        for name in runways.keys():
            t = runways.table(name)
            found[f"{icao}/{name}"] = Runway(
                ident=f"{icao}/{name}",
                lat=math.radians(t.number("lat_deg", -90, 90)),
                lon=math.radians(t.number("lon_deg", -180, 180)),
                elevation=t.number("elevation_ft", -1500, 30000) * FT,
                course=math.radians(t.number("course_deg", 0, 360)),
                length=t.number("length_m", 100, 10000),
                width=t.number("width_m", 5, 200),
                displaced_threshold=t.number("displaced_threshold_m", 0, 3000),
            )
            t.finish()
        airport.finish()
    return found


def runway(ident: str) -> Runway:
    """The runway named "ICAO/NAME" (for example "LROP/08R")."""
    try:
        return _runways()[ident.upper()]
    except KeyError:
        raise ConfigError(
            f"unknown runway '{ident}' (known: {', '.join(sorted(_runways()))})") from None
