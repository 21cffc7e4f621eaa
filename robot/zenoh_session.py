"""Zenoh for robocue's processes: key expressions and sessions.

Keys live under ``<prefix>/<cell>/`` (see :class:`Keys`). A session is opened in peer mode
with multicast scouting and shared memory off, on the endpoints of the link configuration:
the bridge listens, every other process connects. A Zenoh JSON5 file named in the
configuration is read first, so routers, TLS and access control need no code.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import zenoh

from robot.errors import LinkConfigError
from robot.link_config import LinkConfig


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


def session_config(config: LinkConfig, listen: bool) -> zenoh.Config:
    """The Zenoh configuration of one process: the JSON5 file of the link configuration if
    it names one, then peer mode, no multicast scouting, no shared memory, and the listen
    (the bridge) or connect (everyone else) endpoints."""
    settings = config.zenoh
    try:
        z = zenoh.Config.from_file(str(settings.config)) if settings.config else zenoh.Config()
    except Exception as exc:  # zenoh raises its own ZError with the parser's message
        raise LinkConfigError(f"{settings.config}: invalid Zenoh configuration: {exc}") from None
    if settings.config is None:
        z.insert_json5("mode", '"peer"')
        z.insert_json5("scouting/multicast/enabled", "false")
        z.insert_json5("transport/shared_memory/enabled", "false")
    endpoints = settings.listen if listen else settings.connect
    if endpoints:
        z.insert_json5("listen/endpoints" if listen else "connect/endpoints", json.dumps(endpoints))
    return z


def open_session(config: LinkConfig, listen: bool = False) -> zenoh.Session:
    """A Zenoh session for one of robocue's processes (see :func:`session_config`)."""
    try:
        return zenoh.open(session_config(config, listen))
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
