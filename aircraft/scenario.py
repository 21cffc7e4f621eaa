"""Scenarios: TOML files that say which aircraft flies what, from where.

A scenario names an aircraft, a runway (the frame its positions are given in), an initial
condition (on the runway at rest, or airborne and trimmed) and a list of guidance phases
(see :mod:`aircraft.guidance`). The shipped scenarios live in ``aircraft/scenarios/``; a user
writes a new one by copying one of them: no code is needed. The file format is documented
in the documentation's scenarios guide (docs/guides/scenarios.md).
"""

from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from aircraft import guidance
from aircraft.catalog import aircraft_profile
from aircraft.errors import AircraftError, ConfigError, UnknownScenario
from aircraft.flight_model import InitialCondition
from aircraft.motion_axes import MOTION_AXES
from aircraft.runway import Runway, runway
from aircraft.toml_table import Table, load_toml
from aircraft.units import FT, KT

PHASE_KINDS: dict[str, type[guidance.Phase]] = {
    "takeoff": guidance.TakeoffPhase,
    "legs": guidance.LegsPhase,
    "approach": guidance.ApproachPhase,
    "rollout": guidance.RolloutPhase,
    "timed": guidance.TimedPhase,
}

# Allowed ranges of phase parameters, by name suffix (first match wins).
_RANGES: tuple[tuple[str, float, float], ...] = (
    ("flaps", 0.0, 1.0),
    ("throttle", 0.0, 1.0),
    ("brakes", 0.0, 1.0),
    ("elevator", -1.0, 1.0),
    ("aileron", -1.0, 1.0),
    ("rudder", -1.0, 1.0),
    ("nz", -3.0, 9.0),
    ("nz_rate", 0.01, 20.0),
    ("_kt", 0.0, 1000.0),
    ("_fpm", -20000.0, 20000.0),
    ("_ft", -2000.0, 60000.0),
    ("_dps", 0.1, 360.0),
    ("_deg", -360.0, 360.0),
    ("_s", 0.0, 7200.0),
    ("_m", -100000.0, 100000.0),
    ("gain", 0.0, 10.0),
)


def _range(name: str) -> tuple[float, float]:
    for suffix, lo, hi in _RANGES:
        if name.endswith(suffix):
            return lo, hi
    return -math.inf, math.inf


@dataclass(frozen=True, slots=True)
class PhaseSpec:
    """A phase as the file describes it; :meth:`build` makes a fresh phase to fly."""

    kind: str
    params: tuple[tuple[str, object], ...]

    def build(self) -> guidance.Phase:
        return PHASE_KINDS[self.kind](**dict(self.params))


@dataclass(frozen=True, slots=True)
class Scenario:
    """A loaded, validated scenario. nominal_duration and max_duration in [s]."""

    name: str
    description: str
    aircraft: str
    runway: Runway
    initial: InitialCondition
    phases: tuple[PhaseSpec, ...]
    nominal_duration: float
    max_duration: float
    source: str
    judged_on: tuple[str, ...] = ()
    """The motion channels a manoeuvre is judged on (of x, y, z, roll, pitch, yaw; empty
    for a whole flight)."""

    def build_phases(self) -> list[guidance.Phase]:
        return [spec.build() for spec in self.phases]

    def with_aircraft(self, name: str) -> "Scenario":
        """The same scenario flown by another supported aircraft (one with the engine each
        phase fails, if one does)."""
        engines = aircraft_profile(name).engines
        for phase in self.phases:
            engine = dict(phase.params).get("fail_engine")
            if engine is not None and engine >= engines:
                raise ConfigError(f"scenario {self.name}: phase {phase.kind} fails engine "
                                    f"{engine}; the {name} has {engines}")
        return dataclasses.replace(self, aircraft=name)


def _phase_fields(cls: type[guidance.Phase]) -> dict[str, object]:
    hints = typing.get_type_hints(cls)
    return {f.name: hints[f.name] for f in dataclasses.fields(cls) if not f.name.startswith("_")}


def _parse_value(table: Table, key: str, hint: object) -> object:
    args = typing.get_args(hint)
    base = next((a for a in args if a is not type(None)), hint) if args else hint
    if base is bool:
        return table.boolean(key)
    if base is int:
        return table.integer(key, 0, 16)
    if base is float:
        lo, hi = _range(key)
        return table.number(key, lo, hi)
    if base is str:
        return table.string(key)
    raise table.error(key, "cannot be set in a scenario file")


def _parse_waypoints(table: Table) -> tuple[guidance.Waypoint, ...]:
    points = []
    for item in table.tables("waypoints"):
        points.append(guidance.Waypoint(
            x=item.number("x_m", -100000, 100000),
            y=item.number("y_m", -100000, 100000),
            height=item.number("height_ft", -1000, 60000) * FT,
        ))
        item.finish()
    if not points:
        raise table.error("waypoints", "needs at least one waypoint")
    return tuple(points)


def _parse_phase(table: Table, index: int, engines: int) -> PhaseSpec:
    kind = table.string("kind", tuple(PHASE_KINDS))
    cls = PHASE_KINDS[kind]
    fields = _phase_fields(cls)
    params: dict[str, object] = {"name": f"{kind}-{index + 1}"}
    for key in table.keys():
        if key == "kind":
            continue
        if key == "waypoints" and kind == "legs":
            params[key] = _parse_waypoints(table)
        elif key in fields and key != "waypoints":
            params[key] = _parse_value(table, key, fields[key])
    if kind == "legs" and "waypoints" not in params:
        raise table.error("waypoints", "needs at least one waypoint")
    engine = params.get("fail_engine")
    if engine is not None and not 0 <= engine < engines:
        raise table.error("fail_engine", f"engine {engine} of an aircraft with {engines} "
                          f"(0 .. {engines - 1})")
    table.finish()
    return PhaseSpec(kind, tuple(params.items()))


def _parse_initial(table: Table, rw: Runway) -> InitialCondition:
    start = table.string("start", ("ground", "airborne"))
    x = table.number("x_m", -100000, 100000, default=0.0)
    y = table.number("y_m", -100000, 100000, default=0.0)
    lat, lon = rw.to_geodetic(x, y)
    heading = math.radians(table.number("heading_deg", 0, 360, default=math.degrees(rw.course)))
    flaps = table.number("flaps", 0, 1, default=0.0)
    gear_down = table.boolean("gear_down", default=True)
    if start == "ground":
        initial = InitialCondition(lat=lat, lon=lon, terrain_msl=rw.elevation, heading=heading,
                                   flaps=flaps, gear_down=gear_down)
    else:
        height = table.number("height_ft", 1, 60000) * FT
        airspeed = table.number("airspeed_kt", 1, 1000) * KT
        climb = math.radians(table.number("climb_angle_deg", -20, 20, default=0.0))
        initial = InitialCondition(lat=lat, lon=lon, terrain_msl=rw.elevation, heading=heading,
                                   alt_agl=height, airspeed=airspeed, climb_angle=climb,
                                   ground=False, flaps=flaps, gear_down=gear_down)
    table.finish()
    return initial


def _plain_name(root: Table, name: str) -> str:
    """The scenario's name is recorded, printed and made into file names: one printable word
    without path separators."""
    if (not name or name in (".", "..") or any(c in name for c in "/\\")
            or not name.isprintable()):
        raise root.error("name", f"{name!r} is not a plain name (no path separators, control "
                         "characters or NUL)")
    return name


def parse_scenario(path: Path, name: str | None = None) -> Scenario:
    """Loads and validates the scenario file at ``path``."""
    root = load_toml(path)
    aircraft = root.string("aircraft")
    try:
        engines = aircraft_profile(aircraft).engines
    except AircraftError as exc:
        raise root.error("aircraft", str(exc)) from None
    try:
        rw = runway(root.string("runway"))
    except ConfigError as exc:
        raise root.error("runway", str(exc)) from None
    initial = _parse_initial(root.table("initial"), rw)
    phases = tuple(_parse_phase(t, i, engines) for i, t in enumerate(root.tables("phase")))
    if not phases:
        raise root.error("phase", "a scenario needs at least one [[phase]]")
    scenario = Scenario(
        name=_plain_name(root, root.string("name", default=name or path.stem)),
        description=root.string("description"),
        aircraft=aircraft,
        runway=rw,
        initial=initial,
        phases=phases,
        nominal_duration=root.number("nominal_duration_s", 1, 7200),
        max_duration=root.number("max_duration_s", 1, 7200, default=1200.0),
        source=str(path),
        judged_on=_judged_on(root),
    )
    root.finish()
    return scenario


def _judged_on(root: Table) -> tuple[str, ...]:
    if "judged_on" not in root.keys():
        return ()
    value = root.raw("judged_on")
    if (not isinstance(value, list) or not value
            or not all(isinstance(v, str) and v in MOTION_AXES for v in value)
            or len(set(value)) != len(value)):
        raise root.error("judged_on", "expected distinct channels among " + ", ".join(MOTION_AXES))
    return tuple(value)


def _shipped_dir() -> Path:
    return Path(str(resources.files("aircraft") / "scenarios"))


def shipped_scenarios() -> tuple[str, ...]:
    """Names of the scenarios shipped with robocue, sorted."""
    return tuple(sorted(p.stem for p in _shipped_dir().glob("*.toml")))


def load_scenario(name_or_path: str) -> Scenario:
    """A shipped scenario by name, or a scenario file by path."""
    path = Path(name_or_path)
    if path.suffix == ".toml" or path.exists():
        if not path.is_file():
            raise UnknownScenario(name_or_path, shipped_scenarios(), file=True)
        return parse_scenario(path)
    if name_or_path not in shipped_scenarios():
        raise UnknownScenario(name_or_path, shipped_scenarios())
    return parse_scenario(_shipped_dir() / f"{name_or_path}.toml", name_or_path)
