"""The one check every command makes on its output paths before it starts work.

A command that fails half-way through writing is worse than one that refuses at once, so each
command names its inputs and outputs up front and :func:`check_outputs` refuses, on one line,
an output that could not be written whole or that would destroy an input: robocue never writes
over one of its own inputs, never into a device or FIFO (``/dev/null`` would also get a journal
file beside it), and never finds out after a long run that the report cannot be written.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Iterable

from aircraft.errors import OutputError


def _writable_dir(path: Path) -> bool:
    # Tried, not asked (os.access): root is granted everything on paper, also in /proc or on
    # a read-only file system. The probe file is gone on close.
    try:
        with tempfile.TemporaryFile(dir=path):
            return True
    except OSError:
        return False


def _check_file(path: Path) -> None:
    if path.exists():
        if not path.is_file():
            raise OutputError(f"{path}: not a regular file (an output must be a file or a new "
                              "path in an existing directory)")
        try:
            open(path, "ab").close()  # appending nothing changes nothing
        except OSError as exc:
            raise OutputError(f"{path}: cannot write: {exc.strerror}") from None
        return
    parent = path.parent
    if not parent.is_dir():
        raise OutputError(f"{path}: cannot write: {parent} is not an existing directory")
    if not _writable_dir(parent):
        raise OutputError(f"{path}: cannot write in {parent}")


def _check_dir(path: Path) -> None:
    # Directories of figures are created with their parents: the nearest one that exists
    # decides.
    existing = path
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        raise OutputError(f"{path}: not a directory ({existing} is a file)")
    if not _writable_dir(existing):
        raise OutputError(f"{path}: cannot write in {existing}")


def _same(a: Path, b: Path) -> bool:
    if a.exists() and b.exists():
        return os.path.samefile(a, b)
    return os.path.realpath(a) == os.path.realpath(b)


def check_outputs(inputs: Iterable[Path | str | None], files: Iterable[Path | str | None] = (),
                  dirs: Iterable[Path | str | None] = ()) -> None:
    """Raises :class:`OutputError` unless every output can be written whole.

    inputs: the files the command reads (None entries, and names that are no file, such as a
    shipped scenario's, are skipped). files: outputs written as one file each, each an
    existing regular file or a new path in an existing directory. dirs: outputs that are
    directories of files, created when missing. No output may be an input or another output.
    """
    read = [Path(p) for p in inputs if p is not None and Path(p).is_file()]
    written = [(Path(p), _check_file) for p in files if p is not None]
    written += [(Path(p), _check_dir) for p in dirs if p is not None]
    for n, (path, check) in enumerate(written):
        if "\0" in str(path):
            raise OutputError(f"{path!r}: a path cannot hold a NUL character")
        for source in read:
            if _same(path, source):
                raise OutputError(f"{path}: is also an input of this command; robocue never "
                                  "writes over its own input")
        for other, _ in written[:n]:
            if _same(path, other):
                raise OutputError(f"{path}: named for two outputs of this command")
        check(path)
