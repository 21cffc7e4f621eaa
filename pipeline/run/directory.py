"""The private working folder of a run in the temporary directory (``robocue-run-*`` for
``robocue run``, ``robocue-live-*`` for ``robocue live``): the link's files and the run's
credentials. Each holds the pid of the process that made it (file :data:`OWNER_FILE`), so
that the next run of the same user removes those whose process no longer exists: a run
killed with SIGKILL cannot remove its own.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path

OWNER_FILE = "pid"
"""The file in a run's folder that holds its owner's pid."""


@contextlib.contextmanager
def run_directory(prefix: str) -> Iterator[Path]:
    """A new folder ``prefix*`` in the temporary directory for the block, owned by this
    process (its pid in it) and removed after the block; the stale folders of ``prefix``
    (:func:`clear_stale`) are removed first."""
    clear_stale(prefix)
    with tempfile.TemporaryDirectory(prefix=prefix) as directory:
        path = Path(directory)
        (path / OWNER_FILE).write_text(f"{os.getpid()}\n")
        yield path


def clear_stale(prefix: str, parent: Path | None = None) -> list[Path]:
    """Removes the folders ``prefix*`` in ``parent`` (None: the temporary directory) that
    belong to this user and whose owner (the pid in them) no longer exists; returns them. A
    folder without a readable owner (one being made, or left by a robocue that wrote none)
    and anything that is not a folder of this user are left alone."""
    parent = Path(tempfile.gettempdir()) if parent is None else Path(parent)
    removed = []
    for entry in parent.glob(f"{prefix}*"):
        owner = _owner(entry)
        if owner is not None and not _alive(owner):
            shutil.rmtree(entry, ignore_errors=True)
            removed.append(entry)
    return removed


def _owner(entry: Path) -> int | None:
    """The pid that owns the run folder ``entry`` (None: not a folder of this user, or no
    owner to read)."""
    try:
        info = entry.lstat()
        if not stat.S_ISDIR(info.st_mode) or info.st_uid != os.getuid():
            return None
        pid = int((entry / OWNER_FILE).read_text().strip())
    except (OSError, ValueError):
        return None
    return pid if pid > 0 else None


def _alive(pid: int) -> bool:
    """Whether a process ``pid`` exists (another user's counts: a pid taken again)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
