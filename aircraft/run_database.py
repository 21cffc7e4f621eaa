"""Opening a run database: the check every writer makes before it opens one (the file is
robocue's, or new, and reads back whole), and the read-only opening the readers share, which
turns a damaged file into one line naming it (:class:`aircraft.errors.RecordingError`)."""

from __future__ import annotations

import contextlib
import sqlite3
from collections.abc import Iterator
from pathlib import Path

from aircraft.errors import RecordingError

_SQLITE_HEADER = b"SQLite format 3\0"


def _has_schema_version(db: sqlite3.Connection) -> bool:
    try:
        return db.execute("SELECT 1 FROM meta WHERE key = 'schema_version'").fetchone() is not None
    except sqlite3.Error:  # a meta table of another shape: another program's
        return False


def check_run_database(path: Path) -> None:
    """Refuses, before anything is written to it, a file at ``path`` that is not a run database
    of robocue (missing, empty and robocue's own are fine). Every writer of run databases calls
    this first: opening another program's SQLite file would switch it to WAL and add tables.
    A database is robocue's when it holds no table at all or robocue's ``meta`` table with its
    schema version (the motion tables of a run sit next to it). One of robocue's whose pages
    do not read back (SQLite's quick check) is refused too: writing into a damaged file could
    lose what it still holds."""
    path = Path(path)
    if not path.exists() or (path.is_file() and path.stat().st_size == 0):
        return
    try:
        with open(path, "rb") as handle:
            header = handle.read(len(_SQLITE_HEADER))
    except OSError as exc:
        raise RecordingError(f"{path}: cannot read: {exc.strerror}") from None
    if header != _SQLITE_HEADER:
        raise RecordingError(f"{path}: exists and is not a run database (not SQLite); "
                             "refusing to write into it")
    try:
        db = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
        try:
            tables = {row[0] for row in db.execute(
                "SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%'")}
            ours = "meta" in tables and _has_schema_version(db)
            problems = [row[0] for row in db.execute("PRAGMA quick_check(1)")] if ours else []
        finally:
            db.close()
    except sqlite3.Error as exc:
        if "malformed" in str(exc):
            raise RecordingError(_damaged(path, exc) + "; refusing to write into it") from None
        raise RecordingError(f"{path}: cannot open as a run database: {exc}") from None
    if tables and not ours:
        raise RecordingError(f"{path}: a SQLite database of another program (tables: "
                             f"{', '.join(sorted(tables))}); refusing to write into it")
    if ours and problems != ["ok"]:
        raise RecordingError(_damaged(path, problems[0]) + "; refusing to write into it")


def _damaged(path: Path, why) -> str:
    """The one line for a run database whose pages do not read back (``why``: SQLite's
    account, on one line)."""
    return f"{path}: the run database is damaged ({' '.join(str(why).split())})"


def _open_existing(path: Path) -> sqlite3.Connection:
    if not Path(path).is_file():
        raise RecordingError(f"{path}: no such run database")
    db = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
    try:
        db.execute("SELECT id FROM runs LIMIT 1")
        db.execute("SELECT frame FROM samples LIMIT 1")
    except sqlite3.Error as exc:
        db.close()
        if "malformed" in str(exc):
            raise RecordingError(_damaged(path, exc)) from None
        raise RecordingError(f"{path}: not a robocue run database") from None
    return db


@contextlib.contextmanager
def reading(path: Path) -> Iterator[sqlite3.Connection]:
    """The run database at ``path`` open read-only for the block, closed after it; a page
    that does not read back (a damaged file) is a :class:`RecordingError` naming the file.
    A missing table (an older schema) is the block's to handle."""
    db = _open_existing(path)
    try:
        yield db
    except sqlite3.OperationalError as exc:
        if "malformed" in str(exc):
            raise RecordingError(_damaged(path, exc)) from None
        raise
    except sqlite3.DatabaseError as exc:
        raise RecordingError(_damaged(path, exc)) from None
    finally:
        db.close()
