"""A secure link for several hosts, written from a short description of them
(``robocue link-setup SITE.toml --out DIR``).

The description names the site, the controller's address and the hosts, each with its address
and the roles its processes play (:data:`robot.link.security.ROLES`; exactly one host plays
``bridge``, and listens). What is written:

- ``DIR/ca.pem`` and ``DIR/ca-key.pem``: the site's certificate authority (keep the key off
  the hosts; it signs the certificates of new ones);
- ``DIR/<host>/``, one folder to copy to each host: ``ca.pem``, and per role
  ``<role>.pem``/``<role>-key.pem`` (its certificate, common name ``<role>.<host>``, and key),
  ``zenoh-<role>.json5`` (mutual TLS; on the bridge's host, the access control that holds
  every role to its own keys, deny by default) and ``link-<role>.toml`` (the link file to pass
  with ``--link``: the bridge's TLS endpoint, the controller's address, that JSON5 file).

Paths inside a folder are relative to it, so it works wherever it is copied. Keys are
written readable by their owner only. A folder that exists and is not empty is refused.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path

import tomli_w

from aircraft.toml_table import load_toml
from robot.errors import LinkConfigError
from robot.link.certificates import Authority
from robot.link.config import ip_address, load_link
from robot.link.security import ROLES, access_control, write_private
from robot.link.zenoh_session import Keys

_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9-]*$")


@dataclass(frozen=True, slots=True)
class Host:
    """One host of the site: its name (a DNS label), IP address and roles."""

    name: str
    address: str
    roles: tuple[str, ...]


@dataclass(frozen=True, slots=True)
class Site:
    """A site's description: name (the certificates' organisation), certificate validity
    [days], the bridge's Zenoh TLS port, the controller's address and EGM port, the key
    prefix and cell, and the hosts."""

    name: str
    days: int
    port: int
    controller_address: str
    egm_port: int
    prefix: str
    cell: str
    hosts: tuple[Host, ...]

    @property
    def bridge_host(self) -> Host:
        return next(h for h in self.hosts if "bridge" in h.roles)


def load_site(path: Path) -> Site:
    """The site description at ``path``; an error names the file, the key and the line."""
    root = load_toml(Path(path), LinkConfigError)
    shipped = load_link()
    site = root.table("site")
    name = site.string("name")
    if not _NAME.match(name):
        raise site.error("name", f"'{name}' must be letters, digits and '-'")
    days = site.integer("days", 1, 3650, default=825)
    port = site.integer("port", 1, 65535, default=7447)
    prefix = site.string("prefix", default=shipped.prefix)
    cell = site.string("cell", default=shipped.cell)
    site.finish()
    controller = root.table("controller")
    controller_address = ip_address(controller, "address")
    egm_port = controller.integer("egm_port", 1, 65535, default=shipped.egm.bridge_port)
    controller.finish()
    hosts = []
    for table in root.tables("host", default=[]):
        host_name = table.string("name")
        if not _NAME.match(host_name):
            raise table.error("name", f"'{host_name}' must be letters, digits and '-'")
        roles = table.raw("roles")
        if (not isinstance(roles, list) or not roles
                or not all(isinstance(r, str) and r in ROLES for r in roles)
                or len(set(roles)) != len(roles)):
            raise table.error("roles", "expected a list of distinct roles among "
                              + ", ".join(ROLES))
        hosts.append(Host(host_name, ip_address(table, "address"), tuple(roles)))
        table.finish()
    root.finish()
    if not hosts:
        raise LinkConfigError(f"{path}: no [[host]]: describe at least the bridge's host")
    names = [h.name for h in hosts]
    if len(set(names)) != len(names):
        raise LinkConfigError(f"{path}: [[host]] names must differ (two are named alike)")
    bridges = [h.name for h in hosts if "bridge" in h.roles]
    if len(bridges) != 1:
        raise LinkConfigError(f"{path}: exactly one [[host]] must have the role 'bridge' "
                              f"(found {len(bridges)})")
    return Site(name, days, port, controller_address, egm_port, prefix, cell, tuple(hosts))


def common_name(role: str, host: Host) -> str:
    """The common name of ``role``'s certificate on ``host``."""
    return f"{role}.{host.name}"


def _zenoh_file(site: Site, host: Host, role: str) -> dict:
    tls = {"root_ca_certificate": "ca.pem", "enable_mtls": True}
    if role == "bridge":
        tls.update(listen_certificate=f"{role}.pem", listen_private_key=f"{role}-key.pem")
        subjects = {r: {"cert_common_names": sorted(common_name(r, h) for h in site.hosts
                                                    if r in h.roles)}
                    for r in ROLES if r != "bridge" and any(r in h.roles for h in site.hosts)}
        keys = Keys(f"{site.prefix}/{site.cell}")
        return {"transport": {"link": {"tls": tls}},
                "access_control": access_control(keys, subjects)}
    tls.update(connect_certificate=f"{role}.pem", connect_private_key=f"{role}-key.pem",
               verify_name_on_connect=True)
    return {"transport": {"link": {"tls": tls}}}


def _link_file(site: Site, role: str) -> dict:
    endpoint = f"tls/{site.bridge_host.address}:{site.port}"
    data: dict = {"link": {"prefix": site.prefix, "cell": site.cell},
                  "zenoh": {"config": f"zenoh-{role}.json5", "listen": [endpoint],
                            "connect": [endpoint], "insecure": False}}
    if role == "bridge":
        data["egm"] = {"bridge_address": site.bridge_host.address, "bridge_port": site.egm_port,
                       "controller_address": site.controller_address}
    elif role == "controller":  # the mock controller, standing in for the one at the address
        data["egm"] = {"bridge_address": site.bridge_host.address, "bridge_port": site.egm_port,
                       "controller_address": site.controller_address}
    return data


def write_site(site: Site, out: Path) -> list[Path]:
    """Writes the site's set-up into ``out`` (see the module); returns the host folders."""
    out = Path(out)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise LinkConfigError(f"{out}: exists and is not an empty folder: choose a new one "
                              "(a site's keys are never overwritten)")
    out.mkdir(parents=True, exist_ok=True)
    authority = Authority(site.name, site.days)
    (out / "ca.pem").write_bytes(authority.certificate_pem)
    write_private(out / "ca-key.pem", authority.key_pem)
    folders = []
    for host in site.hosts:
        folder = out / host.name
        folder.mkdir(mode=0o700)
        (folder / "ca.pem").write_bytes(authority.certificate_pem)
        for role in host.roles:
            issued = authority.issue(common_name(role, host), host.name, host.address,
                                     server=role == "bridge")
            (folder / f"{role}.pem").write_bytes(issued.certificate_pem)
            write_private(folder / f"{role}-key.pem", issued.key_pem)
            (folder / f"zenoh-{role}.json5").write_text(
                json.dumps(_zenoh_file(site, host, role), indent=2) + "\n")
            (folder / f"link-{role}.toml").write_text(
                f"# robocue link file for the {role} role on {host.name} ({host.address}), "
                f"written by robocue link-setup\n" + tomli_w.dumps(_link_file(site, role)))
        folders.append(folder)
    return folders
