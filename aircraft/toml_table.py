"""Typed, validated access to a TOML table, with errors that name the file, key and line.

Every configuration file of the aircraft package is read through :class:`Table`: each value
is taken with its expected type and allowed range, and :meth:`Table.finish` rejects keys
nobody asked for, so a typo in a scenario is an error rather than a silent default.
"""

from __future__ import annotations

import math
import re
import tomllib
from pathlib import Path
from typing import Any

from aircraft.errors import ConfigError

_MISSING = object()


def read_toml(path: Path, error: type[Exception] = ConfigError) -> tuple[dict[str, Any], str]:
    """(data, text) of the TOML file at ``path``, the one reader of every TOML file robocue
    takes: a file that cannot be read, is not UTF-8 or is not TOML becomes ``error`` (a
    :class:`ConfigError` unless another package passes its own) naming the line."""
    try:
        raw = Path(path).read_bytes()
    except OSError as exc:
        raise error(f"{path}: cannot read: {exc.strerror or exc}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        raise error(f"{path}:{line}: not UTF-8 text (byte 0x{raw[exc.start]:02x}); TOML files "
                    "are UTF-8") from None
    try:
        return tomllib.loads(text), text
    except tomllib.TOMLDecodeError as exc:
        raise error(_syntax_error(path, exc)) from None


_POSITION = re.compile(r"\s*\(at line (\d+), column (\d+)\)\s*$")


def _syntax_error(path: Path, exc: tomllib.TOMLDecodeError) -> str:
    """``file:line: invalid TOML: message (column c)`` on one line, like every other error
    about a place in a file; tomllib puts the position at the end of its message."""
    message = " ".join(str(exc).split())
    position = _POSITION.search(message)
    if position is None:
        return f"{path}: invalid TOML: {message}"
    line, column = position.groups()
    return f"{path}:{line}: invalid TOML: {message[:position.start()]} (column {column})"


def load_toml(path: Path, error: type[Exception] = ConfigError) -> "Table":
    """Parses ``path`` with :func:`read_toml`; the table raises the same ``error`` type."""
    data, text = read_toml(path, error)
    return Table(data, str(path), "", text.splitlines(), error=error)


def read_layered(shipped: Path, user: Path | None,
                 error: type[Exception] = ConfigError) -> tuple[dict[str, Any], str, str]:
    """(data, text, file): the shipped file ``shipped`` (where every default is written)
    with the user's file ``user`` over it, and the text and name of the file errors should
    point to (the user's; the shipped one's when there is no user file). The user's file sets
    any subset of the shipped keys, and a key the shipped file does not have is an error;
    tables merge key by key, any other value (arrays of tables too) replaces the shipped one
    whole."""
    data, text = read_toml(shipped, error)
    file = str(shipped)
    if user is not None:
        override, text = read_toml(Path(user), error)
        file = str(user)
        data = _merged(data, override, "", file, error)
    return data, text, file


def load_layered(shipped: Path, user: Path | None,
                 error: type[Exception] = ConfigError) -> "Table":
    """:func:`read_layered` as a table."""
    data, text, file = read_layered(shipped, user, error)
    return Table(data, file, "", text.splitlines(), error=error)


def _merged(base: dict, override: dict, where: str, file: str,
            error: type[Exception]) -> dict:
    merged = dict(base)
    for key, value in override.items():
        if key not in merged:
            raise error(f"{file}: {where}{key}: unknown key")
        if isinstance(merged[key], dict):
            if not isinstance(value, dict):
                raise error(f"{file}: {where}{key}: expected a table")
            merged[key] = _merged(merged[key], value, f"{where}{key}.", file, error)
        else:
            merged[key] = value
    return merged


class Table:
    """One TOML table; ``where`` is the dotted key path from the file's root."""

    def __init__(self, data: dict[str, Any], file: str, where: str, lines: list[str],
                 start: int = 0, error: type[Exception] = ConfigError):
        self._data = data
        self._error = error
        self._file = file
        self._where = where
        self._lines = lines
        self._start = start  # index of the line where this table's keys begin
        self._used: set[str] = set()

    @property
    def file(self) -> str:
        return self._file

    def _key(self, key: str) -> str:
        return f"{self._where}.{key}" if self._where else key

    def _line_of(self, key: str) -> str:
        pattern = re.compile(rf"^\s*{re.escape(key)}\s*=|[{{,]\s*{re.escape(key)}\s*=")
        for number in range(self._start, len(self._lines)):
            if pattern.search(self._lines[number]):
                return f":{number + 1}"
        return ""

    def _header_line(self, header: str, occurrence: int = 0) -> int:
        """Index of the line after the ``occurrence``-th ``header`` line (else this table's)."""
        seen = 0
        for number in range(self._start, len(self._lines)):
            if self._lines[number].strip().startswith(header):
                if seen == occurrence:
                    return number + 1
                seen += 1
        return self._start

    def error(self, key: str, message: str) -> Exception:
        """An error about ``key`` of this table, located in the file where possible."""
        return self._error(f"{self._file}{self._line_of(key)}: {self._key(key)}: {message}")

    def has(self, key: str) -> bool:
        return key in self._data

    def _get(self, key: str, default: Any) -> Any:
        self._used.add(key)
        if key in self._data:
            return self._data[key]
        if default is _MISSING:
            raise self._error(f"{self._file}: {self._key(key)}: missing (required)")
        return default

    def number(self, key: str, lo: float = -math.inf, hi: float = math.inf,
               default: Any = _MISSING) -> float:
        """A finite number in [lo, hi]; integers are accepted."""
        value = self._get(key, default)
        if value is None:
            return value
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(key, f"expected a number, got {value!r}")
        if not math.isfinite(value) or not lo <= value <= hi:
            raise self.error(key, f"{value!r} is outside the allowed range [{lo:g}, {hi:g}]")
        return float(value)

    def integer(self, key: str, lo: int, hi: int, default: Any = _MISSING) -> int:
        value = self._get(key, default)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(key, f"expected an integer, got {value!r}")
        if not lo <= value <= hi:
            raise self.error(key, f"{value!r} is outside the allowed range [{lo}, {hi}]")
        return value

    def boolean(self, key: str, default: Any = _MISSING) -> bool:
        value = self._get(key, default)
        if not isinstance(value, bool):
            raise self.error(key, f"expected true or false, got {value!r}")
        return value

    def string(self, key: str, choices: tuple[str, ...] | None = None,
               default: Any = _MISSING) -> str:
        value = self._get(key, default)
        if not isinstance(value, str):
            raise self.error(key, f"expected a string, got {value!r}")
        if choices is not None and value not in choices:
            raise self.error(key, f"'{value}' is not one of: {', '.join(choices)}")
        return value

    def table(self, key: str, default: Any = _MISSING) -> "Table":
        value = self._get(key, {} if default is not _MISSING else default)
        if not isinstance(value, dict):
            raise self.error(key, "expected a table")
        name = self._key(key)
        return Table(value, self._file, name, self._lines, self._header_line(f"[{name}]"),
                     self._error)

    def tables(self, key: str, default: Any = _MISSING) -> list["Table"]:
        """An array of tables (``[[key]]`` or ``key = [{...}, ...]``)."""
        value = self._get(key, default)
        if not isinstance(value, list) or not all(isinstance(item, dict) for item in value):
            raise self.error(key, "expected an array of tables")
        name = self._key(key)
        return [Table(item, self._file, f"{name}[{i}]", self._lines,
                      self._header_line(f"[[{name}]]", i), self._error)
                for i, item in enumerate(value)]

    def numbers(self, key: str, length: int, lo: float = -math.inf, hi: float = math.inf,
                default: Any = _MISSING) -> tuple[float, ...]:
        """An array of ``length`` finite numbers, each in [lo, hi]."""
        value = self._get(key, default)
        if (not isinstance(value, (list, tuple)) or len(value) != length
                or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value)):
            raise self.error(key, f"expected an array of {length} numbers, got {value!r}")
        for v in value:
            if not math.isfinite(v) or not lo <= v <= hi:
                raise self.error(key, f"{v!r} is outside the allowed range [{lo:g}, {hi:g}]")
        return tuple(float(v) for v in value)

    def raw(self, key: str, default: Any = _MISSING) -> Any:
        """The value of ``key`` as parsed, for shapes the typed readers do not cover (the
        caller validates it and reports through :meth:`error`)."""
        return self._get(key, default)

    def keys(self) -> tuple[str, ...]:
        return tuple(self._data)

    def finish(self) -> None:
        """Rejects keys that were never read (most often a typo)."""
        unknown = [key for key in self._data if key not in self._used]
        if unknown:
            raise self.error(unknown[0], "unknown key")
