"""Run databases: one SQLite file holds runs, their 60 Hz samples and their events.

Writes go through :class:`RunRecorder` in WAL mode with a commit every ``batch`` frames, so a
process that is killed loses at most about a second; a run that ends in an error keeps every
sample before the error and says why it ended. The recorder holds the file's one writing
connection: the other side of a run (the motion's cues, commands and feedback) adds its
tables and writes them through it (:meth:`RunRecorder.add_tables`,
:meth:`RunRecorder.transaction`), so no two writers of one process wait on each other's
locks. A database may hold several runs; readers take the latest unless told otherwise.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import os
import socket
import sqlite3
import threading
from collections.abc import Iterator
from dataclasses import dataclass, replace
from importlib import metadata
from pathlib import Path

from aircraft.errors import RecordingError
from aircraft.flight_model import Controls
from aircraft.run_database import check_run_database, reading
from aircraft.sample import SAMPLE_FIELDS, AircraftSample, FlightPhase

SCHEMA_VERSION = 2
"""2: the runs table names the process that writes each run (pid, host)."""

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS runs (
    id INTEGER PRIMARY KEY,
    scenario TEXT NOT NULL,
    aircraft TEXT NOT NULL,
    started_utc TEXT NOT NULL,
    software_version TEXT NOT NULL,
    frame_rate_hz REAL NOT NULL,
    integration_rate_hz REAL NOT NULL,
    realtime INTEGER NOT NULL,
    status TEXT NOT NULL,
    message TEXT NOT NULL DEFAULT '',
    frames INTEGER NOT NULL DEFAULT 0,
    duration_s REAL NOT NULL DEFAULT 0,
    late_frames INTEGER NOT NULL DEFAULT 0,
    ended_utc TEXT,
    pid INTEGER,
    host TEXT
);
CREATE TABLE IF NOT EXISTS samples (
    run_id INTEGER NOT NULL REFERENCES runs(id),
    frame INTEGER NOT NULL,
    {columns},
    PRIMARY KEY (run_id, frame)
) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS controls (
    run_id INTEGER NOT NULL REFERENCES runs(id),
    frame INTEGER NOT NULL,
    elevator REAL NOT NULL, aileron REAL NOT NULL, rudder REAL NOT NULL, steer REAL NOT NULL,
    throttle1 REAL, throttle2 REAL, throttle3 REAL, throttle4 REAL,
    flaps REAL NOT NULL, gear_down INTEGER NOT NULL, brakes REAL NOT NULL,
    PRIMARY KEY (run_id, frame)
) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS events (
    run_id INTEGER NOT NULL REFERENCES runs(id),
    t REAL NOT NULL,
    kind TEXT NOT NULL,
    message TEXT NOT NULL
);
"""


def _column_sql() -> str:
    kinds = {"wow": "INTEGER NOT NULL", "phase": "TEXT NOT NULL"}
    return ",\n    ".join(f"{name} {kinds.get(name, 'REAL NOT NULL')}" for name in SAMPLE_FIELDS)


def software_version() -> str:
    try:
        return metadata.version("robocue")
    except metadata.PackageNotFoundError:
        return "unknown"


def _utc_now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="milliseconds")


def _connect(path: Path) -> sqlite3.Connection:
    check_run_database(path)
    try:
        db = sqlite3.connect(path, check_same_thread=False)
        db.execute("PRAGMA journal_mode=WAL")
        db.execute("PRAGMA synchronous=NORMAL")
    except sqlite3.Error as exc:
        raise RecordingError(f"{path}: cannot open as a run database: {exc}") from None
    return db


class RunRecorder:
    """Records one run into the database at ``path`` (created when missing).

    batch: frames per commit (60: one commit a second at 60 Hz).
    """

    def __init__(self, path: Path, batch: int = 60):
        self.path = Path(path)
        self._batch = batch
        self._lock = threading.RLock()  # the one connection, whichever thread writes
        self._db = _connect(self.path)
        try:
            self._db.executescript(_SCHEMA.format(columns=_column_sql()))
            present = _run_columns(self._db)
            for column, kind in _WRITER_COLUMNS:  # a database of schema version 1
                if column not in present:
                    self._db.execute(f"ALTER TABLE runs ADD COLUMN {column} {kind}")
            self._db.execute("INSERT OR REPLACE INTO meta VALUES ('schema_version', ?)",
                             (str(SCHEMA_VERSION),))
            self._db.commit()
        except sqlite3.Error as exc:
            raise RecordingError(f"{self.path}: not a robocue run database: {exc}") from None
        self._pending: list[tuple] = []
        self._controls: list[tuple] = []
        self._run_id: int | None = None
        self._frames = 0
        self._last_t = 0.0
        self._insert = (f"INSERT INTO samples (run_id, frame, {', '.join(SAMPLE_FIELDS)}) "
                        f"VALUES ({', '.join('?' * (len(SAMPLE_FIELDS) + 2))})")

    @property
    def run_id(self) -> int | None:
        return self._run_id

    @property
    def last_t(self) -> float:
        """Time of the last sample appended [s] (0 before the first)."""
        return self._last_t

    def begin(self, scenario: str, aircraft: str, frame_rate: float, integration_rate: float,
              realtime: bool) -> int:
        """Opens a run; returns its id. Rates in [Hz]."""
        with self._lock:
            cur = self._insert_run(scenario, aircraft, frame_rate, integration_rate, realtime)
        self._run_id = cur.lastrowid
        return self._run_id

    def _insert_run(self, scenario: str, aircraft: str, frame_rate: float,
                    integration_rate: float, realtime: bool) -> sqlite3.Cursor:
        cur = self._db.execute(
            "INSERT INTO runs (scenario, aircraft, started_utc, software_version, frame_rate_hz,"
            " integration_rate_hz, realtime, status, pid, host)"
            " VALUES (?, ?, ?, ?, ?, ?, ?, 'running', ?, ?)",
            (scenario, aircraft, _utc_now(), software_version(), frame_rate, integration_rate,
             int(realtime), os.getpid(), socket.gethostname()))
        self._db.commit()
        return cur

    def append(self, s: AircraftSample) -> None:
        row = [self._run_id, self._frames]
        for name in SAMPLE_FIELDS:
            value = getattr(s, name)
            row.append(value.value if name == "phase" else int(value) if name == "wow" else value)
        self._pending.append(tuple(row))
        self._frames += 1
        self._last_t = s.t
        if len(self._pending) >= self._batch:
            self.flush()

    def controls(self, c: Controls) -> None:
        """The controls the flight model flies into the next frame appended with (table
        ``controls``, keyed by that frame; the first frame has none). Throttles of up to four
        engines, NULL past the aircraft's."""
        throttle = (list(c.throttle) + [None] * 4)[:4]
        self._controls.append((self._run_id, self._frames, c.elevator, c.aileron, c.rudder,
                               c.steer, *throttle, c.flaps, int(c.gear_down), c.brakes))

    def event(self, t: float, kind: str, message: str) -> None:
        """Records an event at sim time ``t`` [s] (phase change, failure, late frame...),
        committed at once (events are rare, and each is worth keeping if the process dies)."""
        with self._lock, self._db:
            self._db.execute("INSERT INTO events VALUES (?, ?, ?, ?)",
                             (self._run_id, t, kind, message))

    def flush(self) -> None:
        # One transaction: an interrupt (Ctrl-C, SIGTERM) anywhere in it rolls it back and
        # leaves the samples to be written whole by the flush of the clean stop.
        with self._lock:
            self._flush()

    def _flush(self) -> None:
        try:
            with self._db:
                if self._pending:
                    self._db.executemany(self._insert, self._pending)
                if self._controls:
                    self._db.executemany(f"INSERT INTO controls VALUES ({', '.join('?' * 13)})",
                                         self._controls)
                self._db.execute("UPDATE runs SET frames = ?, duration_s = ? WHERE id = ?",
                                 (self._frames, self._last_t, self._run_id))
        except BaseException:
            if self._committed():
                self._pending.clear()
                self._controls.clear()
            raise
        self._pending.clear()
        self._controls.clear()

    def _committed(self) -> bool:
        """Whether the pending samples (or, without any, controls) are in the database
        already: an interrupt can arrive just after the commit, before the flush has taken
        note (its first frame tells)."""
        if self._pending:
            run, frame = self._pending[0][:2]
            table = "samples"
        elif self._controls:
            run, frame = self._controls[0][:2]
            table = "controls"
        else:
            return False
        return self._db.execute(f"SELECT 1 FROM {table} WHERE run_id = ? AND frame = ?",
                                (run, frame)).fetchone() is not None

    def finish(self, status: str, message: str = "", late_frames: int | None = None) -> None:
        """Closes the run with ``status`` ('completed', 'diverged', 'failed', 'interrupted')
        and ``message``; ``late_frames`` None keeps the count recorded (a run judged again
        after its flight ended, say failed by what the robot did)."""
        self.flush()
        with self._lock, self._db:
            self._db.execute(
                "UPDATE runs SET status = ?, message = ?, late_frames = COALESCE(?, late_frames), "
                "ended_utc = ? WHERE id = ?", (status, message, late_frames, _utc_now(),
                                               self._run_id))

    def add_tables(self, schema: str) -> None:
        """Creates, where missing, the tables of another side of the run (``schema``: SQL
        ``CREATE TABLE IF NOT EXISTS`` statements), written through :meth:`transaction`."""
        try:
            with self._lock:
                self._db.executescript(schema)
        except sqlite3.Error as exc:
            raise RecordingError(f"{self.path}: cannot add tables: {exc}") from None

    @contextlib.contextmanager
    def transaction(self) -> Iterator[sqlite3.Connection]:
        """The database's connection for one transaction of another side of the run:
        committed when the block ends, rolled back when it raises (an interrupt too). Other
        threads' writes wait for it; the block itself writes through the connection given,
        never through the recorder (SQLite's transactions do not nest)."""
        with self._lock, self._db:
            yield self._db

    def query_one(self, sql: str, parameters: tuple = ()) -> tuple | None:
        """The first row ``sql`` selects, read on the recorder's connection (what a writer
        of another side needs to know of what is in already)."""
        with self._lock:
            return self._db.execute(sql, parameters).fetchone()

    def close(self) -> None:
        with self._lock:
            if self._db is not None:
                self.flush()
                self._db.close()
                self._db = None

    def __enter__(self) -> "RunRecorder":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@dataclass(frozen=True, slots=True)
class RunInfo:
    """One row of the runs table. Rates in [Hz], duration in [s]; pid and host of the process
    that wrote the run (None in databases of schema version 1). A run still 'running' whose
    process is gone from this host reads as 'vanished' (killed, or the host crashed)."""

    id: int
    scenario: str
    aircraft: str
    started_utc: str
    software_version: str
    frame_rate_hz: float
    integration_rate_hz: float
    realtime: bool
    status: str
    message: str
    frames: int
    duration_s: float
    late_frames: int
    pid: int | None = None
    host: str | None = None


_WRITER_COLUMNS = (("pid", "INTEGER"), ("host", "TEXT"))


def _run_columns(db: sqlite3.Connection) -> set[str]:
    return {row[1] for row in db.execute("PRAGMA table_info(runs)")}


def _process_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


def _as_read(info: RunInfo) -> RunInfo:
    """``info`` with a run whose writer vanished marked so (other hosts' runs are taken as
    they read: their processes cannot be seen from here)."""
    if (info.status != "running" or info.pid is None or info.host != socket.gethostname()
            or _process_alive(info.pid)):
        return info
    return replace(info, status="vanished", message=(
        f"the recording process (pid {info.pid} on {info.host}) ended without closing the run"))


def list_runs(path: Path) -> list[RunInfo]:
    with reading(path) as db:
        present = _run_columns(db)
        columns = ", ".join(c if c in present else "NULL" for c in RunInfo.__slots__)
        rows = db.execute(f"SELECT {columns} FROM runs ORDER BY id").fetchall()
    return [_as_read(RunInfo(*row[:7], bool(row[7]), *row[8:])) for row in rows]


def pick_run(path: Path, run_id: int | None = None) -> RunInfo:
    """The run ``run_id`` of the database at ``path`` (the latest when None);
    :class:`RecordingError` naming the runs there if it has no such run, or none."""
    runs = list_runs(path)
    if not runs:
        raise RecordingError(f"{path}: holds no run")
    if run_id is None:
        return runs[-1]
    for info in runs:
        if info.id == run_id:
            return info
    raise RecordingError(f"{path}: no run {run_id} (runs: {', '.join(str(r.id) for r in runs)})")


def read_run(path: Path, run_id: int | None = None) -> tuple[RunInfo, list[AircraftSample]]:
    """The run ``run_id`` (the latest when None) and its samples in frame order."""
    info = pick_run(path, run_id)
    with reading(path) as db:
        rows = db.execute(f"SELECT {', '.join(SAMPLE_FIELDS)} FROM samples WHERE run_id = ? "
                          "ORDER BY frame", (info.id,)).fetchall()
    wow = SAMPLE_FIELDS.index("wow")
    samples = [AircraftSample(*row[:wow], bool(row[wow]), FlightPhase(row[wow + 1])) for row in rows]
    return info, samples


def read_events(path: Path, run_id: int) -> list[tuple[float, str, str]]:
    """(t [s], kind, message) of the run's events in time order."""
    with reading(path) as db:
        return db.execute("SELECT t, kind, message FROM events WHERE run_id = ? ORDER BY t, rowid",
                          (run_id,)).fetchall()


def read_controls(path: Path, run_id: int) -> list[tuple[int, Controls]]:
    """(frame, the controls flown into it) of the run's controls, in frame order."""
    with reading(path) as db:
        try:
            rows = db.execute("SELECT frame, elevator, aileron, rudder, steer, throttle1,"
                              " throttle2, throttle3, throttle4, flaps, gear_down, brakes"
                              " FROM controls WHERE run_id = ? ORDER BY frame",
                              (run_id,)).fetchall()
        except sqlite3.OperationalError as exc:
            if "no such table" not in str(exc):
                raise
            rows = []  # written before robocue recorded controls
    return [(frame, Controls(elevator=e, aileron=a, rudder=r, steer=st,
                             throttle=tuple(v for v in throttle if v is not None),
                             flaps=fl, gear_down=bool(gear), brakes=b))
            for frame, e, a, r, st, *throttle, fl, gear, b in rows]
