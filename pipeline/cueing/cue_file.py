"""Cue series on disk: the CSV layout ``robocue cue`` writes.

One header line, then one row per frame. Columns: ``t`` [s]; head ``x,y,z`` [m], ``vx,vy,vz``
[m/s], ``ax,ay,az`` [m/s²] in the cell frame (x forward, y left, z up) from neutral; head
``roll,pitch,yaw`` [rad] (right side down, nose up, nose right positive) and their rates
``droll,dpitch,dyaw`` [rad/s]; ``tilt_roll,tilt_pitch`` [rad] and ``tilt_roll_rate,
tilt_pitch_rate`` [rad/s]; the aircraft pilot's ``ac_fx,ac_fy,ac_fz`` [m/s²] and
``ac_p,ac_q,ac_r`` [rad/s] and the simulator pilot's ``sim_fx ... sim_r`` in body axes;
sensed signals ``ac_sensed_{x,y,z,roll,pitch,yaw}`` and ``sim_sensed_...`` (m/s² for the
otoliths, sensed deg/s for the canals); ``held`` 1 where the input was replaced.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from pipeline.cueing.stage import CueSeries
from pipeline.cueing.vestibular import AXES
from pipeline.errors import CueInputError

_GROUPS = (
    ("position", ("x", "y", "z")),
    ("velocity", ("vx", "vy", "vz")),
    ("acceleration", ("ax", "ay", "az")),
    ("attitude", ("roll", "pitch", "yaw")),
    ("angular_velocity", ("droll", "dpitch", "dyaw")),
    ("tilt", ("tilt_roll", "tilt_pitch")),
    ("tilt_rate", ("tilt_roll_rate", "tilt_pitch_rate")),
    ("f_aircraft", ("ac_fx", "ac_fy", "ac_fz")),
    ("omega_aircraft", ("ac_p", "ac_q", "ac_r")),
    ("f_simulator", ("sim_fx", "sim_fy", "sim_fz")),
    ("omega_simulator", ("sim_p", "sim_q", "sim_r")),
    ("sensed_aircraft", tuple(f"ac_sensed_{a}" for a in AXES)),
    ("sensed_simulator", tuple(f"sim_sensed_{a}" for a in AXES)),
)

COLUMNS: tuple[str, ...] = ("t", *(c for _, cols in _GROUPS for c in cols), "held")


def write_cues(series: CueSeries, path: Path) -> None:
    table = np.column_stack([series.t, *(getattr(series, name) for name, _ in _GROUPS),
                             series.held.astype(float)])
    try:
        with open(path, "w", newline="", encoding="utf-8") as out:
            writer = csv.writer(out)
            writer.writerow(COLUMNS)
            for row in table:
                writer.writerow([repr(float(v)) for v in row[:-1]] + [int(row[-1])])
    except OSError as exc:
        raise CueInputError(f"{path}: cannot write: {exc.strerror}") from None
