"""The link's processes on loopback: the bridge and the mock controller (``python -m
robot.link``; and, on demand, a command publisher) as processes of their own over real UDP
and Zenoh, with fault injection (EGM impairment between controller and bridge; the
publisher killed and restarted; the controller restarted). ``robocue run`` and ``robocue
live`` launch the link with it; the test suite and ``tools/soak_egm.py`` drive it as a
hardware-in-the-loop harness.

Every port is picked free on 127.0.0.1; :meth:`LinkProcesses.close` stops every process
(SIGTERM, then SIGKILL), closes the launcher's own Zenoh session and leaves nothing behind.
The processes are tied to the launching process by a lifeline (:mod:`robot.link.lifeline`):
should it end without closing them (SIGKILL), they stop on their own and free their ports.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import tomli_w
import zenoh

from aircraft.toml_table import read_layered
from robot.errors import LinkConfigError, LinkProcessError, LinkTimeout, MessageError
from robot.link.config import DEFAULT_LINK, LinkConfig, load_link
from robot.link.lifeline import Lifeline
from robot.link.messages import (
    BridgeStatus,
    ControllerStatus,
    JointState,
    MockControl,
    Stamper,
    decode,
)
from robot.link.ports import free_port
from robot.link.security import ROLES, RunCredentials
from robot.link.udp_impairment import Impairment, UdpImpairment
from robot.link.zenoh_session import Keys, close_session, file_keys, open_session

ROOT = Path(__file__).resolve().parents[2]


@dataclass
class LaunchSettings:
    """What the launcher sets up: the link file the processes start from (None: the shipped
    one) and, where not None, what to use instead of its track channel set-up, cycle [s]
    (the mock's and the bridge's), watchdog [s] and lockstep; the impairment between
    controller and bridge (None: direct); the CPU the bridge and the mock controller share
    (None: wherever the system puts them); the cell file both processes guard and play
    (None: the shipped cell), the one the chain plans for."""

    link: Path | None = None
    cell: Path | None = None
    track: str | None = None
    mock_cycle: float | None = None
    watchdog: float | None = None
    impairment: Impairment | None = None
    lockstep: bool | None = None
    link_cpu: int | None = None
    cell_name: str = field(default_factory=lambda: f"hil{os.getpid()}")


def link_toml(cell: str, zenoh_port: int, bridge_port: int, track_port: int,
              track: str | None = None, mock_cycle: float | None = None,
              watchdog: float | None = None, priority: int | None = None,
              lockstep: bool | None = None, base: Path | None = None,
              zenoh_config: Path | None = None, controller_port: int = 0) -> str:
    """A link file for the processes on loopback: the link file ``base`` over the shipped
    ``link.toml``, as :func:`robot.link.config.load_link` reads it (None: the shipped one),
    with the cell named ``cell``, the Zenoh and EGM ports given, every address on 127.0.0.1,
    EGM from ``controller_port`` of it (0: any), the Zenoh file ``zenoh_config`` (None: none, and the
    link explicitly insecure: for tests of one process on loopback), and each of the other
    arguments that is not None in place of the file's value. Everything else is the file's."""
    data, _, _ = read_layered(DEFAULT_LINK, base, LinkConfigError)
    data["link"]["cell"] = cell
    data["zenoh"]["config"] = "" if zenoh_config is None else str(Path(zenoh_config).resolve())
    data["zenoh"]["insecure"] = zenoh_config is None
    data["zenoh"]["listen"] = data["zenoh"]["connect"] = [f"tcp/127.0.0.1:{zenoh_port}"]
    data["egm"].update(bridge_address="127.0.0.1", controller_address="127.0.0.1",
                       controller_port=controller_port, bridge_port=bridge_port,
                       track_port=track_port)
    for table, key, value in (("egm", "track", track), ("egm", "cycle_s", mock_cycle),
                              ("mock", "cycle_s", mock_cycle), ("egm", "lockstep", lockstep),
                              ("bridge", "watchdog_s", watchdog),
                              ("bridge", "realtime_priority", priority),
                              ("mock", "realtime_priority", priority)):
        if value is not None:
            data[table][key] = value
    return tomli_w.dumps(data)


def _user_zenoh(base: LinkConfig) -> tuple[Path | None, dict]:
    """The Zenoh file the link configuration ``base`` names (None if none) and its keys."""
    config = base.zenoh.config
    return (None, {}) if config is None else (config, file_keys(config))


class _Process:
    """``python -m module args...`` as a child process (the link's own processes:
    ``robot.link``), ending with ``lifeline``; its output lines are kept."""

    def __init__(self, name: str, args: list[str], lifeline: Lifeline,
                 module: str = "robot.link", ready: str = ""):
        self.name = name
        self.lines: list[str] = []
        self._marker = ready
        self._ready = threading.Event()
        self.popen = subprocess.Popen(
            lifeline.command(module, args), cwd=ROOT, stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT, text=True, start_new_session=True,
            pass_fds=lifeline.pass_fds)
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.popen.stdout:
            self.lines.append(line.rstrip("\n"))
            if line.startswith(self._marker):
                self._ready.set()
        self.popen.wait()  # ended: wait_ready sees it
        self._ready.set()

    def wait_ready(self, timeout: float = 20.0) -> None:
        if not self._ready.wait(timeout) or self.popen.poll() is not None:
            raise LinkProcessError(f"{self.name} did not start: {' | '.join(self.lines[-5:])}")

    def kill(self) -> None:
        if self.popen.poll() is None:
            try:
                os.killpg(self.popen.pid, signal.SIGKILL)
            except ProcessLookupError:  # ended meanwhile (the reader's wait collected it)
                pass
        self.popen.wait(timeout=10)
        self._reader.join(timeout=5)

    def stop(self, timeout: float = 10.0) -> int:
        if self.popen.poll() is None:
            self.popen.send_signal(signal.SIGTERM)
            try:
                self.popen.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.kill()
        self._reader.join(timeout=5)
        return self.popen.returncode


class LinkProcesses:
    """A bridge and a mock controller (and, on demand, a publisher) on loopback."""

    def __init__(self, directory: Path, settings: LaunchSettings | None = None):
        self.settings = settings = settings or LaunchSettings()
        self.directory = Path(directory)
        zenoh_port, bridge_port, track_port = (free_port(), free_port(socket.SOCK_DGRAM),
                                               free_port(socket.SOCK_DGRAM))
        self._ports = (zenoh_port, bridge_port, track_port)
        # The link's security: the user's Zenoh file passes through to every process; unless
        # it authenticates them itself, each role gets credentials of its own for this run,
        # and the bridge's peer lets each put and read only its own keys.
        base = load_link(settings.link)
        user_file, user_keys = _user_zenoh(base)
        self.keys = Keys(f"{base.prefix}/{settings.cell_name}")
        self.credentials = None
        if user_file is None or "auth" not in user_keys.get("transport", {}):
            self.credentials = RunCredentials(self.directory / "credentials", self.keys,
                                              user_keys)
        self._user_file = user_file
        self._files: dict[tuple[str, int, int], Path] = {}
        # EGM from one port only: the mock controller's, chosen here (or, behind an
        # impairment, the proxy's; two proxies, for a track of its own, send from two ports:
        # any port of loopback then). A port bound first by anyone else is never served.
        self._controller_port = free_port(socket.SOCK_DGRAM)
        self._accepted_port = self._controller_port
        own_track = (settings.track or base.egm.track) == "own"
        self._proxies: list[UdpImpairment] = []
        fronts = {}
        if settings.impairment is not None:
            fronts = {bridge_port: free_port(socket.SOCK_DGRAM)}
            if own_track:
                fronts[track_port] = free_port(socket.SOCK_DGRAM)
            for real, front in fronts.items():
                self._proxies.append(UdpImpairment(("127.0.0.1", front), ("127.0.0.1", real),
                                                   settings.impairment))
            self._accepted_port = 0 if own_track else self._proxies[0].back_port
        self.bridge_config = self.link_file("bridge")
        self.config = load_link(self.bridge_config)
        self.controller_config = self.link_file("controller", fronts.get(bridge_port),
                                                fronts.get(track_port))
        self.bridge: _Process | None = None
        self.controller: _Process | None = None
        self.publisher: _Process | None = None
        self.bridge_status: BridgeStatus | None = None
        self.controller_status: ControllerStatus | None = None
        self.unreadable_statuses = 0
        self._session: zenoh.Session | None = None
        self._role_sessions: list[zenoh.Session] = []
        self._subscribers: list = []
        self._watchers: list = []
        self._control = None
        self._stamper = Stamper()
        self._lifeline = Lifeline()

    def link_file(self, role: str, bridge_port: int | None = None,
                  track_port: int | None = None) -> Path:
        """The link file a process of ``role`` (one of :data:`robot.link.security.ROLES`)
        starts from: the launched link's ports, with that role's credentials (written once,
        readable by this user only). ``bridge_port``/``track_port``: EGM ports other than the
        bridge's (the controller behind an impairment)."""
        if role not in ROLES:
            raise ValueError(f"unknown link role {role!r}")
        zenoh_port, bridge, track = self._ports
        bridge = bridge if bridge_port is None else bridge_port
        track = track if track_port is None else track_port
        key = (role, bridge, track)
        if key not in self._files:
            zenoh_file = (self._user_file if self.credentials is None
                          else self.credentials.zenoh_file(role))
            settings = self.settings
            path = self.directory / f"{role}-{bridge}.toml"
            path.write_text(link_toml(settings.cell_name, zenoh_port, bridge, track,
                                      settings.track, settings.mock_cycle, settings.watchdog,
                                      lockstep=settings.lockstep, base=settings.link,
                                      zenoh_config=zenoh_file,
                                      controller_port=(self._accepted_port if role == "bridge"
                                                       else self._controller_port)))
            self._files[key] = path
        return self._files[key]

    def open_session(self, role: str) -> zenoh.Session:
        """A Zenoh session of this process in ``role``, closed with the harness."""
        session = open_session(load_link(self.link_file(role)))
        self._role_sessions.append(session)
        return session

    # -- processes ------------------------------------------------------------------------

    def start(self) -> "LinkProcesses":
        try:
            self.bridge = _Process("bridge", ["bridge", "--link", str(self.bridge_config),
                                              *self._cell_args(), *self._cpu_args()],
                                   self._lifeline, ready="bridge: serving")
            self.bridge.wait_ready()
            for proxy in self._proxies:
                proxy.start()
            self._session = open_session(load_link(self.link_file("supervisor")))
            self._subscribers = [
                self._session.declare_subscriber(self.keys.bridge_status, self._on_bridge),
                self._session.declare_subscriber(self.keys.controller_status, self._on_controller),
            ]
            self._control = self._session.declare_publisher(self.keys.mock_control)
            self.start_controller()
        except BaseException:  # an interrupt while starting too: no process left behind
            self.close()
            raise
        return self

    def _cell_args(self) -> list[str]:
        cell = self.settings.cell
        return [] if cell is None else ["--cell", str(Path(cell).resolve())]

    def _cpu_args(self) -> list[str]:
        cpu = self.settings.link_cpu
        return [] if cpu is None else ["--cpu", str(cpu)]

    def start_controller(self, start: list[float] | None = None) -> None:
        """Starts the mock controller, its robot at ``start`` (seven SI axes; None: the
        cell's neutral pose)."""
        where = [] if start is None else ["--start", ",".join(repr(float(v)) for v in start)]
        self.controller = _Process("mock-robot", ["mock-robot", "--link",
                                                  str(self.controller_config), *where,
                                                  *self._cell_args(), *self._cpu_args()],
                                   self._lifeline, ready="mock-robot: sending")
        self.controller.wait_ready()

    def restart_controller(self) -> None:
        """The controller goes away (killed) and comes back: a new process, a new session,
        its robot standing where the last joint state put it (as a real cell's would)."""
        heard = threading.Event()
        last: list[bytes] = []

        def take(sample) -> None:
            if not last:
                last.append(sample.payload.to_bytes())
                heard.set()

        watching = self.watch(self.keys.joint_state, take)
        heard.wait(2.0)
        self.controller.kill()  # within a cycle or two of the state heard
        self.unwatch(watching)
        self.controller_status = None
        self.start_controller(list(decode(JointState, last[0]).positions) if last else None)

    def start_publisher(self, module: str, args: list[str]) -> None:
        """Starts ``python -m module args... --link FILE`` (FILE: the motion role's link file)
        as the link's command publisher, tied to the harness and stopped with it."""
        self.publisher = _Process("publisher", [*args, "--link", str(self.link_file("motion"))],
                                  self._lifeline, module)
        self.publisher.wait_ready()

    def kill_publisher(self) -> None:
        self.publisher.kill()

    def control(self, action: str) -> None:
        """Drives the mock controller: motors_on, motors_off, rapid_start, rapid_stop, restart."""
        message = self._stamper.stamp(MockControl())
        message.action = action
        self._control.put(message.SerializeToString())

    # -- status ---------------------------------------------------------------------------

    # A status that does not decode is counted and the last good one kept: the statuses
    # are for supervision, and the next comes within a cycle.

    def _on_bridge(self, sample) -> None:
        try:
            self.bridge_status = decode(BridgeStatus, sample.payload.to_bytes())
        except MessageError:
            self.unreadable_statuses += 1

    def _on_controller(self, sample) -> None:
        try:
            self.controller_status = decode(ControllerStatus, sample.payload.to_bytes())
        except MessageError:
            self.unreadable_statuses += 1

    def check_alive(self) -> None:
        """Raises LinkProcessError if the bridge or the controller process has ended."""
        for process in (self.bridge, self.controller):
            if process is not None and process.popen.poll() is not None:
                raise LinkProcessError(f"the {process.name} process ended "
                                       f"(exit status {process.popen.returncode})")

    @property
    def session(self) -> zenoh.Session:
        """The harness's own Zenoh session (connected to the bridge), in the supervisor's role:
        it reads the link's statuses, states and controls and drives the mock controller."""
        return self._session

    def watch(self, key: str, callback):
        """Subscribes ``callback(sample)`` to ``key`` for the life of the harness (or until
        :meth:`unwatch`); returns the subscription."""
        subscriber = self._session.declare_subscriber(key, callback)
        self._watchers.append(subscriber)
        return subscriber

    def unwatch(self, subscriber) -> None:
        """Ends a subscription of :meth:`watch` (no more callbacks once it returns)."""
        if subscriber in self._watchers:
            self._watchers.remove(subscriber)
            subscriber.undeclare()

    def wait_for(self, predicate, timeout: float, what: str) -> None:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            try:
                if predicate(self):
                    return
            except (AttributeError, TypeError):
                pass
            time.sleep(0.05)
        raise LinkTimeout(f"timed out after {timeout} s waiting for {what}; bridge: "
                             f"{self.bridge_status}; controller: {self.controller_status}")

    # -- teardown -------------------------------------------------------------------------

    def close(self) -> None:
        # The bridge before the controller: it brings the robot to rest first.
        for process in (self.publisher, self.bridge, self.controller):
            if process is not None:
                process.stop()
        close_session(self._session, (*self._subscribers, *self._watchers, self._control))
        self._subscribers, self._watchers, self._control, self._session = [], [], None, None
        for session in self._role_sessions:
            session.close()
        self._role_sessions = []
        for proxy in self._proxies:
            proxy.close()
        self._proxies = []
        self._lifeline.close()

    def __enter__(self) -> "LinkProcesses":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()
