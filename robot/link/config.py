"""The link configuration: Zenoh between robocue's processes, EGM to the controller, and the
settings of the bridge and of the mock controller (``robot/data/link.toml``, copyable).

Every value is validated on load; an error names the file, the key and the line.
"""

from __future__ import annotations

import ipaddress
import re
from dataclasses import dataclass
from pathlib import Path

from aircraft.toml_table import Table, load_layered
from robot.errors import LinkConfigError

DEFAULT_LINK = Path(__file__).resolve().parents[1] / "data" / "link.toml"

_NAME = re.compile(r"^[A-Za-z0-9_-]+$")


@dataclass(frozen=True, slots=True)
class ZenohSettings:
    """config: a Zenoh JSON5 file read first ("" for none); listen: the bridge's endpoints;
    connect: the endpoints every other process connects to; insecure: a link without
    authentication is accepted (with a warning) instead of refused."""

    config: Path | None
    listen: tuple[str, ...]
    connect: tuple[str, ...]
    insecure: bool = False


@dataclass(frozen=True, slots=True)
class EgmSettings:
    """The EGM channel(s): the bridge's UDP address and port(s), the one controller address
    EGM is accepted from, whether the track rides in the robot channel ("same") or has its
    own ("own"), and the controller cycle [s]. lockstep: simulated time for offline runs (the
    mock controller asks for the next cycle when the last was answered, the bridge answers
    when the commands cover it), instead of the controller's wall-clock cycle.
    controller_port: the one UDP port EGM is accepted from (0: the first port heard on each
    channel, until it falls silent)."""

    bridge_address: str
    bridge_port: int
    controller_address: str
    track: str
    track_port: int
    cycle: float
    lockstep: bool = False
    controller_port: int = 0


@dataclass(frozen=True, slots=True)
class BridgeSettings:
    """watchdog [s]: commands older than this bring the robot to rest; lead [s]: setpoints
    held ahead of playback (absorbs Zenoh jitter); max_lead [s]: a stream further ahead is
    trimmed; status_hz; speed_tolerance: factor on each cell limit in the bridge's own check;
    realtime_priority: SCHED_FIFO priority of the EGM thread (0: ordinary scheduling)."""

    watchdog: float
    lead: float
    max_lead: float
    status_hz: float
    speed_tolerance: float
    realtime_priority: int = 0


@dataclass(frozen=True, slots=True)
class MockSettings:
    """The mock IRC5: cycle [s], position gain [1/s], reference filter bandwidth [Hz], extra
    delay [cycles], communication timeout [s], supervision tolerance (factor on the cell's
    speed and acceleration), jump threshold [cycles at full speed], status rate [Hz],
    SCHED_FIFO priority of the cycle thread (0: ordinary)."""

    cycle: float
    position_gain: float
    filter_hz: float
    delay_cycles: int
    comm_timeout: float
    speed_tolerance: float
    max_step_cycles: float
    status_hz: float
    realtime_priority: int = 0


@dataclass(frozen=True, slots=True)
class LinkConfig:
    prefix: str
    cell: str
    zenoh: ZenohSettings
    egm: EgmSettings
    bridge: BridgeSettings
    mock: MockSettings
    source: str


def ip_address(table: Table, key: str) -> str:
    """The IP address at ``key`` of ``table`` (an error naming the key if it is not one)."""
    value = table.string(key)
    try:
        ipaddress.ip_address(value)
    except ValueError:
        raise table.error(key, f"'{value}' is not an IP address") from None
    return value


def _endpoints(table: Table, key: str) -> tuple[str, ...]:
    value = table.raw(key)
    if not isinstance(value, list) or not all(isinstance(v, str) and "/" in v for v in value):
        raise table.error(key, "expected an array of Zenoh endpoints such as \"tcp/127.0.0.1:7447\"")
    return tuple(value)


def load_link(path: Path | None = None) -> LinkConfig:
    """The link file at ``path`` over the shipped ``link.toml`` (any subset of its keys; the
    shipped file alone when None)."""
    root = load_layered(DEFAULT_LINK, path, LinkConfigError)
    path = Path(path) if path is not None else DEFAULT_LINK

    link = root.table("link")
    prefix, cell = link.string("prefix"), link.string("cell")
    for key, value in (("prefix", prefix), ("cell", cell)):
        if not _NAME.match(value):
            raise link.error(key, f"'{value}' must be letters, digits, '-' or '_'")
    link.finish()

    z = root.table("zenoh")
    config_name = z.string("config")
    config = None
    if config_name:
        config = (path.parent / config_name).resolve()
        if not config.is_file():
            raise z.error("config", f"no such file: {config}")
    zenoh = ZenohSettings(config, _endpoints(z, "listen"), _endpoints(z, "connect"),
                          z.boolean("insecure"))
    z.finish()

    e = root.table("egm")
    egm = EgmSettings(ip_address(e, "bridge_address"), e.integer("bridge_port", 1, 65535),
                      ip_address(e, "controller_address"), e.string("track", ("same", "own")),
                      e.integer("track_port", 1, 65535), e.number("cycle_s", 0.001, 0.1),
                      e.boolean("lockstep"), e.integer("controller_port", 0, 65535))
    if egm.track == "own" and egm.track_port == egm.bridge_port:
        raise e.error("track_port", "must differ from bridge_port when the track has its own channel")
    e.finish()

    b = root.table("bridge")
    bridge = BridgeSettings(b.number("watchdog_s", 0.01, 10.0), b.number("lead_s", 0.0, 1.0),
                            b.number("max_lead_s", 0.02, 10.0), b.number("status_hz", 0.1, 100.0),
                            b.number("speed_tolerance", 1.0, 1.5),
                            b.integer("realtime_priority", 0, 99))
    if bridge.max_lead <= bridge.lead:
        raise b.error("max_lead_s", "must be larger than lead_s")
    b.finish()

    m = root.table("mock")
    mock = MockSettings(m.number("cycle_s", 0.001, 0.1), m.number("position_gain", 0.0, 20.0),
                        m.number("filter_hz", 0.5, 1000.0), m.integer("delay_cycles", 0, 50),
                        m.number("comm_timeout_s", 0.01, 60.0), m.number("speed_tolerance", 1.0, 2.0),
                        m.number("max_step_cycles", 1.0, 100.0), m.number("status_hz", 0.1, 100.0),
                        m.integer("realtime_priority", 0, 99))
    m.finish()
    root.finish()
    return LinkConfig(prefix, cell, zenoh, egm, bridge, mock, str(path))
