"""A recorded run's motion read back for replay: frame times, the commanded axes at each
frame, what the pilot senses in the aircraft and in the simulator, the events.

The axes come from the ``joint_commands`` table (the setpoints the controller was sent,
every 4 ms): at each frame, the setpoint in force at its time (the last sent for a time at
or before it; before the first, the first). A frame's own setpoints start one controller
cycle after its time, so this is the previous frame's last. Sensed signals come from
``cues``, NaN where a frame recorded none (a live flight's pauses).
"""

from __future__ import annotations

import sqlite3
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from aircraft.errors import RecordingError
from aircraft.recording import RunInfo, pick_run, read_events
from aircraft.run_database import reading


@dataclass(frozen=True)
class RecordedMotion:
    """One run's motion. t: frame times (N,) [s]; axes: (N, 7) track [m], joints [rad];
    sensed_aircraft, sensed_simulator: (N, 6) in the vestibular models' units
    (:mod:`pipeline.cueing.vestibular`); events: (t [s], kind, message)."""

    run: RunInfo
    t: np.ndarray
    axes: np.ndarray
    sensed_aircraft: np.ndarray
    sensed_simulator: np.ndarray
    events: list = field(default_factory=list)


def read_motion(path: Path, run_id: int | None = None) -> RecordedMotion:
    """The motion of run ``run_id`` (the latest when None) in the run database ``path``;
    :class:`RecordingError` if the run has none (a flight recorded by ``robocue fly``)."""
    path = Path(path)
    info = pick_run(path, run_id)
    with reading(path) as db:
        try:
            cues = db.execute(
                "SELECT t, ac_x, ac_y, ac_z, ac_roll, ac_pitch, ac_yaw, sim_x, sim_y, sim_z, "
                "sim_roll, sim_pitch, sim_yaw FROM cues WHERE run_id = ? ORDER BY frame",
                (info.id,)).fetchall()
            commands = db.execute(
                "SELECT t, track, q1, q2, q3, q4, q5, q6 FROM joint_commands WHERE run_id = ? "
                "ORDER BY t, rowid", (info.id,)).fetchall()
        except sqlite3.OperationalError as exc:
            if "no such table" not in str(exc):
                raise
            cues, commands = [], []  # a flight recorded without its motion
    if not cues or not commands:
        raise RecordingError(f"{path}: run {info.id} ({info.scenario}) holds no robot motion; "
                             "robocue run and robocue live --out record it")
    cue_rows = np.array(cues, dtype=float)  # NULL reads as None, as NaN here
    command_rows = np.array(commands, dtype=float)
    t = cue_rows[:, 0]
    in_force = np.searchsorted(command_rows[:, 0], t, side="right") - 1
    axes = command_rows[np.maximum(in_force, 0), 1:8]
    return RecordedMotion(info, t, axes, cue_rows[:, 1:7], cue_rows[:, 7:13],
                          read_events(path, info.id))
