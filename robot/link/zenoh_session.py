"""Zenoh for robocue's processes: key expressions and sessions.

Keys live under ``<prefix>/<cell>/`` (see :class:`Keys`). A session is opened with
multicast scouting and shared memory off, on the endpoints of the link configuration: the
bridge listens as a peer, every other process connects as a client with no listener of its
own. A Zenoh JSON5 file named in the configuration is read first, so routers, TLS and access
control need no code; these defaults hold for every key the file does not set itself.

A session opens only on an authenticated link (the file sets mutual TLS or user/password),
unless the link file says ``[zenoh] insecure = true``, which is warned about.
"""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass
from pathlib import Path

import json5
import zenoh

from robot.errors import LinkConfigError
from robot.link.config import LinkConfig


@dataclass(frozen=True, slots=True)
class Keys:
    """The key expressions of one cell."""

    root: str

    @classmethod
    def of(cls, config: LinkConfig) -> "Keys":
        return cls(f"{config.prefix}/{config.cell}")

    @property
    def joint_command(self) -> str:
        return f"{self.root}/joints/command"

    @property
    def joint_state(self) -> str:
        return f"{self.root}/joints/state"

    @property
    def bridge_status(self) -> str:
        return f"{self.root}/bridge/status"

    @property
    def controller_status(self) -> str:
        return f"{self.root}/controller/status"

    @property
    def aircraft_state(self) -> str:
        return f"{self.root}/aircraft/state"

    @property
    def pilot_controls(self) -> str:
        return f"{self.root}/pilot/controls"

    @property
    def mock_control(self) -> str:
        return f"{self.root}/mock/control"


def file_keys(path: Path) -> dict:
    """The keys the Zenoh JSON5 file at ``path`` sets itself (zenoh's own reading fills in
    every default, so it cannot tell an explicit value from an absent one)."""
    try:
        data = json5.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        message = " ".join(str(exc).split())
        raise LinkConfigError(f"{path}: invalid Zenoh configuration: {message}") from None
    if not isinstance(data, dict):
        raise LinkConfigError(f"{path}: invalid Zenoh configuration: expected an object")
    return data


_ABSENT = object()


def _get(keys: dict, path: str, default=None):
    """The value at the slash-separated key ``path`` of ``keys`` (a parsed JSON5 file;
    ``default`` if absent)."""
    node = keys
    for part in path.split("/"):
        if not isinstance(node, dict) or part not in node:
            return default
        node = node[part]
    return node


def _sets(keys: dict, path: str) -> bool:
    """Whether ``keys`` holds the slash-separated key ``path``."""
    return _get(keys, path, _ABSENT) is not _ABSENT


def authenticates(keys: dict, listen: bool, endpoints: tuple[str, ...] = ()) -> bool:
    """Whether a Zenoh configuration (parsed JSON5) makes its process authenticate on
    ``endpoints``: mutual TLS with every endpoint a TLS one (``tls/``, ``quic/``), or
    user/password (a listener checks its peers against a dictionary; a connecting process
    presents a user and a password)."""
    if (_get(keys, "transport/link/tls/enable_mtls") is True and endpoints
            and all(e.split("/", 1)[0] in ("tls", "quic") for e in endpoints)):
        return True
    usrpwd = _get(keys, "transport/auth/usrpwd")
    if not isinstance(usrpwd, dict):
        return False
    if listen:
        return bool(usrpwd.get("dictionary_file"))
    return bool(usrpwd.get("user")) and bool(usrpwd.get("password"))


_FILE_KEYS = tuple(f"transport/link/tls/{name}" for name in (
    "root_ca_certificate", "listen_certificate", "listen_private_key", "connect_certificate",
    "connect_private_key")) + ("transport/auth/usrpwd/dictionary_file",)
"""The keys of a Zenoh file that name files (relative ones are taken from the file's folder)."""

_warned = False


def _check_authenticated(config: LinkConfig, explicit: dict, listen: bool) -> None:
    """Refuses a link without authentication unless ``[zenoh] insecure`` is true (then warns,
    once per process, on stderr)."""
    global _warned
    settings = config.zenoh
    endpoints = (settings.listen if listen else settings.connect) or tuple(
        _get(explicit, "listen/endpoints" if listen else "connect/endpoints") or ())
    if authenticates(explicit, listen, tuple(endpoints)):
        return
    if not config.zenoh.insecure:
        what = "a dictionary_file" if listen else "a user and password"
        raise LinkConfigError(
            f"{config.source}: [zenoh] the link has no authentication: name a Zenoh file in "
            f"config with mutual TLS on tls/ endpoints or user/password ({what}; robocue "
            "link-setup writes them), or set insecure = true")
    if not _warned:
        _warned = True
        print(f"robocue: warning: {config.source}: the link has no authentication "
              "([zenoh] insecure = true): any process that reaches it can move the robot",
              file=sys.stderr, flush=True)


def session_config(config: LinkConfig, listen: bool) -> zenoh.Config:
    """The Zenoh configuration of one process: the JSON5 file of the link configuration if
    it names one, the safe defaults for each key the file leaves out, and the listen (the
    bridge) or connect (everyone else) endpoints.

    The defaults: no multicast scouting, no shared memory; the listening process a peer; a
    connecting one a client with no listen endpoints, so it opens no port (Zenoh's peer
    default listens on every interface) and its traffic goes through the listening peer,
    which forwards for its clients (peers forward nothing between other peers)."""
    settings = config.zenoh
    explicit = file_keys(settings.config) if settings.config else {}
    _check_authenticated(config, explicit, listen)
    try:
        z = zenoh.Config.from_file(str(settings.config)) if settings.config else zenoh.Config()
    except Exception as exc:  # zenoh raises its own ZError with the parser's message
        raise LinkConfigError(f"{settings.config}: invalid Zenoh configuration: {exc}") from None
    defaults = {"mode": '"peer"' if listen else '"client"',
                "scouting/multicast/enabled": "false",
                "transport/shared_memory/enabled": "false"}
    if not listen:
        defaults["listen/endpoints"] = "[]"
    for key, value in defaults.items():
        if not _sets(explicit, key):
            z.insert_json5(key, value)
    for key in _FILE_KEYS:
        # A file the JSON5 file names relative to itself: a host's folder works wherever it is.
        name = _get(explicit, key)
        if isinstance(name, str) and name and not Path(name).is_absolute():
            z.insert_json5(key, json.dumps(str((settings.config.parent / name).resolve())))
    endpoints = settings.listen if listen else settings.connect
    if endpoints:
        z.insert_json5("listen/endpoints" if listen else "connect/endpoints", json.dumps(endpoints))
    return z


def open_session(config: LinkConfig, listen: bool = False) -> zenoh.Session:
    """A Zenoh session for one of robocue's processes (see :func:`session_config`)."""
    try:
        return zenoh.open(session_config(config, listen))
    except LinkConfigError:
        raise  # names the file already
    except Exception as exc:
        raise LinkConfigError(f"{config.source}: cannot open a Zenoh session: {exc}") from None


def close_session(session: zenoh.Session | None, entities) -> None:
    """Undeclares the publishers and subscribers (None entries skipped), then closes the
    session (if any)."""
    for entity in entities:
        if entity is not None:
            entity.undeclare()
    if session is not None:
        session.close()
