"""The CSV layout of aircraft time series, shared by ``robocue export`` and the cueing input.

One header line, then one row per frame; columns as in :data:`aircraft.sample.SAMPLE_FIELDS`
(``t,fx,fy,fz,p,q,r,pdot,qdot,rdot,phi,theta,psi,lat,lon,alt_msl,alt_agl,climb_rate,
airspeed,groundspeed,mach,nz,wow,phase``) in the units of :mod:`aircraft.sample`. ``wow`` is
0 or 1, ``phase`` one of the :class:`~aircraft.sample.FlightPhase` values.

Recordings from other simulators need only the columns of :data:`REQUIRED_COLUMNS`; missing
optional columns read as 0 (``wow`` as 0, ``phase`` as ``cruise``), missing angular
accelerations are differentiated from the rates, and ``nz`` defaults to ``-fz / g``.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Iterable, Iterator

import numpy as np

from aircraft.errors import RecordingError
from aircraft.sample import NUMERIC_FIELDS, SAMPLE_FIELDS, AircraftSample, FlightPhase
from aircraft.units import G0

REQUIRED_COLUMNS: tuple[str, ...] = ("t", "fx", "fy", "fz", "p", "q", "r", "phi", "theta", "psi")
MAX_FRAME_STEP = 0.1
"""Median time step [s] above which ``t`` is probably not in seconds (milliseconds, frames)."""
G_UNITS = (0.5, 2.0)
"""Median |f| range that suggests specific force in g (level flight reads about 1) rather than
m/s² (about 9.81)."""


def write_csv(samples: Iterable[AircraftSample], path: Path) -> int:
    """Writes ``samples`` to ``path``; returns the number of rows."""
    count = 0
    try:
        with open(path, "w", newline="", encoding="utf-8") as out:
            writer = csv.writer(out)
            writer.writerow(SAMPLE_FIELDS)
            for s in samples:
                row = []
                for name in SAMPLE_FIELDS:
                    value = getattr(s, name)
                    if name == "phase":
                        row.append(value.value)
                    elif name == "wow":
                        row.append(int(value))
                    else:
                        row.append(repr(float(value)))
                writer.writerow(row)
                count += 1
    except OSError as exc:
        raise RecordingError(f"{path}: cannot write: {exc.strerror}") from None
    return count


def read_csv(path: Path, allow_non_finite: bool = False) -> list[AircraftSample]:
    """Reads aircraft samples in the documented layout; errors name the line and column.

    allow_non_finite: accept NaN and infinite values (in every column but ``t``), for a
    consumer that guards its input itself, as the cueing stage does; by default they are
    errors.
    """
    try:
        handle = open(path, newline="", encoding="utf-8")
    except OSError as exc:
        raise RecordingError(f"{path}: cannot read: {exc.strerror}") from None
    with handle:
        reader = csv.reader(handle)
        try:
            rows = _read_rows(path, reader, allow_non_finite)
        except UnicodeDecodeError:
            raise RecordingError(f"{path}: not UTF-8 text (the CSV layout is UTF-8)") from None
        except csv.Error as exc:  # a field over the csv module's limit, a stray NUL...
            raise RecordingError(f"{path}:{reader.line_num}: {exc}") from None
    if not rows:
        raise RecordingError(f"{path}: no data rows")
    return _complete(rows)


def _read_rows(path: Path, reader: Iterator[list[str]],
               allow_non_finite: bool) -> list[dict[str, object]]:
    header = next(reader, None)
    if header is None:
        raise RecordingError(f"{path}: empty file")
    header = [h.strip() for h in header]
    missing = [c for c in REQUIRED_COLUMNS if c not in header]
    if missing:
        raise RecordingError(f"{path}:1: missing column(s): {', '.join(missing)}")
    unknown = [c for c in header if c not in SAMPLE_FIELDS]
    if unknown:
        raise RecordingError(f"{path}:1: unknown column(s): {', '.join(unknown)}")
    repeated = sorted({c for c in header if header.count(c) > 1})
    if repeated:
        raise RecordingError(f"{path}:1: repeated column(s): {', '.join(repeated)}")
    index = {name: header.index(name) for name in header}
    rows: list[dict[str, object]] = []
    for line, row in enumerate(reader, start=2):
        if not row:
            continue
        if len(row) != len(header):
            raise RecordingError(f"{path}:{line}: {len(row)} values, expected {len(header)}")
        values: dict[str, object] = {}
        for name, col in index.items():
            text = row[col].strip()
            if name == "phase":
                try:
                    values[name] = FlightPhase(text)
                except ValueError:
                    raise RecordingError(f"{path}:{line}: phase: unknown phase '{text}'") from None
                continue
            try:
                number = float(text)
            except ValueError:
                raise RecordingError(f"{path}:{line}: {name}: not a number: '{text}'") from None
            if not math.isfinite(number) and (name == "t" or not allow_non_finite):
                raise RecordingError(f"{path}:{line}: {name}: not a finite number: '{text}'")
            values[name] = number
        if rows and values["t"] <= rows[-1]["t"]:
            raise RecordingError(f"{path}:{line}: t: time does not increase")
        rows.append(values)
    return rows


def unit_warnings(samples: list[AircraftSample]) -> list[str]:
    """One line per column whose values look like another unit than the layout's (t in ms,
    specific force in g): a recording from another simulator is cued anyway, but the reader
    is told. Non-finite values are left out (the cueing stage guards them)."""
    t = np.array([s.t for s in samples])
    f = np.array([(s.fx, s.fy, s.fz) for s in samples])
    found = []
    if len(t) > 1 and (step := float(np.median(np.diff(t)))) > MAX_FRAME_STEP:
        found.append(f"t: median frame step {step:.3g} s (t must be in seconds, not ms or frames)")
    magnitude = np.linalg.norm(f[np.isfinite(f).all(axis=1)], axis=1)
    if magnitude.size and G_UNITS[0] < (median := float(np.median(magnitude))) < G_UNITS[1]:
        found.append(f"fx, fy, fz: median |f| {median:.3g} (level flight is 9.81 m/s²: are "
                     "the forces in g?)")
    return found


def _complete(rows: list[dict[str, object]]) -> list[AircraftSample]:
    for rate, accel in (("p", "pdot"), ("q", "qdot"), ("r", "rdot")):
        if accel in rows[0]:
            continue
        for i, row in enumerate(rows):
            a, b = rows[max(i - 1, 0)], rows[min(i + 1, len(rows) - 1)]
            dt = b["t"] - a["t"]
            row[accel] = (b[rate] - a[rate]) / dt if dt > 0 else 0.0
    samples = []
    for row in rows:
        row.setdefault("nz", -row["fz"] / G0)
        row.setdefault("phase", FlightPhase.CRUISE)
        values = {name: float(row.get(name, 0.0)) for name in NUMERIC_FIELDS}
        samples.append(AircraftSample(**values, wow=bool(row.get("wow", 0.0)), phase=row["phase"]))
    return samples
