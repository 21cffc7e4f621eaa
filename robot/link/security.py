"""Who may say what on the link: the roles of robocue's processes, the access-control rules
that hold each to its own keys, and the credentials a run makes for its own processes.

Every Zenoh message of the link passes the listening peer (the bridge, or the router of a
multi-host set-up), and that peer enforces Zenoh's access control: with ``deny`` the default,
a role may put only the keys it owns and subscribe only to the keys it reads (:data:`ROLES`).
A process is matched to its role by its Zenoh user name (user/password authentication) or by
the common name of its certificate (mutual TLS); a process that cannot authenticate cannot
connect at all.

:class:`RunCredentials` writes, for one run on loopback, a password per role (random, from
:mod:`secrets`), the listener's dictionary of them and each role's Zenoh JSON5 file, in a
directory only the run's user may read (mode 0700, files 0600).
"""

from __future__ import annotations

import json
import os
import secrets
from dataclasses import dataclass
from pathlib import Path

from robot.link.zenoh_session import Keys


@dataclass(frozen=True, slots=True)
class Role:
    """What one process of the link may do: the keys it puts and the keys it subscribes to
    (names of :class:`robot.link.zenoh_session.Keys` properties)."""

    puts: tuple[str, ...]
    reads: tuple[str, ...]


ROLES: dict[str, Role] = {
    # The bridge listens and holds the rules; its own rules matter where a router listens.
    "bridge": Role(("joint_state", "bridge_status"), ("joint_command",)),
    "controller": Role(("controller_status",), ("mock_control",)),
    "motion": Role(("joint_command",), ("aircraft_state", "joint_state", "bridge_status")),
    "flight": Role(("aircraft_state",), ("pilot_controls",)),
    "pilot": Role(("pilot_controls",), ()),
    "supervisor": Role(("mock_control",), ("bridge_status", "controller_status", "joint_state",
                                            "aircraft_state", "pilot_controls")),
}
"""robocue's link roles. motion: cueing and robot motion (``robocue motion``, the chain of
``run`` and ``live``); flight: the flight model publishing its states (``fly --publish``);
pilot: the pilot's controls; controller: the mock controller; supervisor: what watches the
link and drives the mock controller (``run``'s and ``live``'s own session, the test harness)."""


def access_control(keys: Keys, subjects: dict[str, dict]) -> dict:
    """Zenoh's ``access_control`` section for the roles in ``subjects`` (role name: the
    subject's matching fields, e.g. ``{"usernames": ["motion"]}`` or
    ``{"cert_common_names": ["motion"]}``): every message denied unless a rule allows it."""
    rules, policies = [], []

    def allow(rule: str, message: str, flow: str, names: tuple[str, ...]) -> str:
        rules.append({"id": rule, "messages": [message], "flows": [flow],
                      "permission": "allow", "key_exprs": [getattr(keys, k) for k in names]})
        return rule

    for name in subjects:
        role = ROLES[name]
        ids = []
        if role.puts:
            # Putting comes in from the role; the subscriptions to what it puts go out to it
            # (a publisher sends only where someone subscribes).
            ids += [allow(f"{name}-puts", "put", "ingress", role.puts),
                    allow(f"{name}-sees-subscribers", "declare_subscriber", "egress", role.puts)]
        if role.reads:
            # Subscribing comes in from the role; what it reads goes out to it.
            ids += [allow(f"{name}-subscribes", "declare_subscriber", "ingress", role.reads),
                    allow(f"{name}-reads", "put", "egress", role.reads)]
        if ids:
            policies.append({"id": f"{name}-policy", "rules": ids, "subjects": [name]})
    return {"enabled": True, "default_permission": "deny", "rules": rules,
            "subjects": [{"id": name, **match} for name, match in subjects.items()],
            "policies": policies}


def write_private(path: Path, data: bytes | str) -> None:
    """Writes ``data`` to a new file ``path`` readable and writable by its owner only, from
    the start (never through a link, never over a file that exists)."""
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o600)
    with os.fdopen(fd, "wb") as out:
        out.write(data.encode("utf-8") if isinstance(data, str) else data)


class RunCredentials:
    """Per-run credentials for the link's processes on loopback, written into ``directory``
    (created private if it does not exist; made private if it does)."""

    def __init__(self, directory: Path, keys: Keys, base: dict | None = None):
        """``base``: the user's Zenoh configuration (parsed JSON5) each file starts from."""
        self.directory = Path(directory)
        self.directory.mkdir(mode=0o700, parents=True, exist_ok=True)
        os.chmod(self.directory, 0o700)
        self.passwords = {name: secrets.token_urlsafe(24) for name in ROLES}
        dictionary = self.directory / "zenoh-users.txt"
        write_private(dictionary, "".join(f"{name}:{password}\n"
                                          for name, password in self.passwords.items()))
        self._files: dict[str, Path] = {}
        acl = access_control(keys, {name: {"usernames": [name]} for name in ROLES
                                    if name != "bridge"})
        # The user's settings but where the processes listen and connect, and as what: each
        # role's link file says that (the bridge listens, the others connect to it).
        shared = {k: v for k, v in (base or {}).items() if k not in ("mode", "listen", "connect")}
        for name, password in self.passwords.items():
            data = json.loads(json.dumps(shared))
            auth = {"user": name, "password": password}
            if name == "bridge":
                auth["dictionary_file"] = str(dictionary)
                data["access_control"] = acl
            data.setdefault("transport", {}).setdefault("auth", {})["usrpwd"] = auth
            path = self.directory / f"zenoh-{name}.json5"
            write_private(path, json.dumps(data, indent=2) + "\n")
            self._files[name] = path

    def zenoh_file(self, role: str) -> Path:
        """The Zenoh JSON5 file of ``role`` (one of :data:`ROLES`)."""
        return self._files[role]
