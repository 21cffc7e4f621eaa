"""The EGM bridge: joint commands from Zenoh in, EGM to the robot controller out.

The bridge is EGM's "sensor": a UDP server that answers every ``EgmRobot`` the controller
sends (every 4 ms) with an ``EgmSensor`` at once, from the reference player's buffer; Zenoh
arrivals only fill that buffer, on their own thread, so no reply ever waits on the network.
Only the controller's datagrams are served (:mod:`robot.link.egm_session` says which, and
when a session starts anew); malformed, foreign or stale ones are dropped and counted, and
so is one whose feedback the robot cannot have reached (an axis further from its last
verified position than full speed could take it, or, after the controller's timeout, away
from where the last session left the robot): nothing unverified is answered, taken as
feedback or published. Joint commands come from one source at a time (a second one is
refused and counted until the first has been silent beyond the watchdog); those outside
the cell's working or speed limits are refused whole; every reference passes the player's
limit guard and the clearance guard (the cell's collision model).

No thread of the bridge dies of an exception unseen: one caught while serving a datagram or
a command is an event, a counted internal error, the reason in the status's ``fault``, and a
stop of every player (the reference of that cycle made without the planner, braking from the
last one sent). A fault that does not pass (``FAILURES_TO_END`` rounds in a row) ends the EGM
thread, and ``robocue bridge`` exits on it.

It publishes the controller's feedback (``joints/state``) after each reply and its status
(``bridge/status``: state, counters, reply latency from the kernel's receipt of the datagram
to the reply leaving) a few times a second.
"""

from __future__ import annotations

import math
import select
import socket
import struct
import threading
import time

import numpy as np
import zenoh

from robot.cell import Cell
from robot.errors import MessageError, RefusedCommand, RobotError
from robot.link.config import LinkConfig
from robot.link.egm import ROBOT, TRACK, ControllerMessage, decode_robot, robot_values, sensor_bytes
from robot.link import egm_session
from robot.link.egm_session import NEW_PORT, RESTARTED, SAME, STALE, ControllerSessions
from robot.link.latency import LatencyHistogram
from robot.link.messages import BridgeStatus, JointState, Stamper, decode_joint_command
from robot.link.realtime import request_realtime
from robot.link.reference_player import HOLDING, WAITING, ReferencePlayer
from robot.link.service import LinkService
from robot.link.zenoh_session import Keys, open_session
from robot.model.kinematics import RobotModel

SO_TIMESTAMPNS = getattr(socket, "SO_TIMESTAMPNS", 35)
_TIMESPEC = struct.Struct("@qq")
LOCKSTEP_WAIT = 0.5
"""Longest a lockstep reply waits for the commands to cover its cycle [s, wall clock]."""
POSITION_SLACK = 1e-3
"""What a reported axis may be off the reach of full speed [m, rad] (rounding, the clock's
jitter)."""
NEW_SESSION_SLACK = 0.02
"""How far [m, rad] a new session's first feedback may be from where the last session left
the robot (between its last feedback and the last reference)."""
STOP_TIMEOUT = 5.0
"""Longest the bridge waits for the robot to come to rest when asked to stop [s] (a stop
from full speed takes under two)."""
FOREIGN_BATCH = 16
"""Datagrams read from the shared socket (anyone but the bound controller) between two looks
at the controller's own."""
QUIET = 0.1
"""A controller not heard for this long [s] is not being served: a stop waits no longer."""
FAILURES_TO_END = 250
"""This many failed rounds of the EGM thread in a row (a cycle's wait apart: about a second)
end it: the fault is not passing, and ``robocue bridge`` exits on it."""


def _zero_unknown(values: list[float]) -> list[float]:
    """An axis not reported yet (NaN) as 0; every value the controller sent is finite."""
    return [v if v == v else 0.0 for v in values]


def _udp_server(address: str, port: int, peer: tuple[str, int] | None = None) -> socket.socket:
    """A UDP socket on ``address``:``port``; with ``peer``, connected to it, so that the kernel
    hands it that peer's datagrams only (the port is shared, SO_REUSEPORT, with the socket
    that hears everyone else: the same user's sockets only)."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEPORT, 1)
        sock.bind((address, port))
        if peer is not None:
            sock.connect(peer)
    except OSError as exc:
        sock.close()
        raise RobotError(f"cannot listen for EGM on {address}:{port}: {exc.strerror}") from None
    sock.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMPNS, 1)
    sock.setblocking(False)
    return sock


class EgmBridge(LinkService):
    """Serves one controller for ``cell`` as ``config`` says. :meth:`start` opens the sockets
    and the Zenoh session and starts serving on a thread of its own; :meth:`close` stops."""

    thread_name = "egm-bridge"

    def __init__(self, config: LinkConfig, cell: Cell):
        super().__init__()
        self.config = config
        self.keys = Keys.of(config)
        # One player per channel: each advances once per message of its own channel, so a
        # track on its own channel gets every cycle's reference exactly once too.
        lockstep, model = config.egm.lockstep, RobotModel(cell)
        channels = (ROBOT, TRACK) if config.egm.track == "own" else (ROBOT,)
        self.players = {channel: ReferencePlayer(cell, config.bridge, config.egm.cycle, lockstep,
                                                 model) for channel in channels}
        self.player = self.players[ROBOT]
        self.latency = LatencyHistogram()
        self.counts = {"controller_messages": 0, "replies": 0, "dropped_foreign": 0,
                       "dropped_malformed": 0, "dropped_stale": 0, "dropped_implausible": 0,
                       "commands_refused": 0, "commands_foreign": 0, "internal_errors": 0}
        self.fault = ""
        """The last exception caught on one of the bridge's threads ("" if none)."""
        self._sessions = ControllerSessions(config.egm.controller_address,
                                            config.egm.controller_port)
        self._v_reach = np.array([a.speed for a in cell.axes]) * config.bridge.speed_tolerance
        self._lock = threading.Lock()
        self._arrived = threading.Condition(self._lock)
        self._seq = {ROBOT: 0, TRACK: 0}
        self._feedback = np.full(7, math.nan)
        self._references: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self._prepared: dict[str, tuple[bytes, np.ndarray, np.ndarray]] = {}
        """Per channel, the next reply and the reference (positions, speeds) it carries."""
        self._sent: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        """Per channel, the reference of the last reply sent."""
        self._winding_down = False
        self._bound: dict[str, socket.socket] = {}
        """Per channel, a socket connected to the controller's port (its datagrams only)."""
        self._bound_to: dict[str, tuple[str, int]] = {}
        self._source: str | None = None
        """The command source followed (None before the first command)."""
        self._foreign_sources: set[str] = set()
        self._publishers: dict[str, object] = {}
        self._stampers = {"state": Stamper(), "status": Stamper()}
        self._t0 = time.monotonic()

    # -- life cycle -----------------------------------------------------------------------

    def _open(self) -> None:
        egm = self.config.egm
        self._sockets[ROBOT] = _udp_server(egm.bridge_address, egm.bridge_port)
        if egm.track == "own":
            self._sockets[TRACK] = _udp_server(egm.bridge_address, egm.track_port)
        self._session = session = open_session(self.config, listen=True)
        drop = zenoh.CongestionControl.DROP
        self._publishers = {
            "state": session.declare_publisher(self.keys.joint_state, congestion_control=drop,
                                               express=True),
            "status": session.declare_publisher(self.keys.bridge_status, congestion_control=drop),
        }
        self._entities = [*self._publishers.values(),
                          session.declare_subscriber(self.keys.joint_command, self._on_command)]

    # -- Zenoh side -----------------------------------------------------------------------

    def _on_command(self, sample: zenoh.Sample) -> None:
        try:
            self._take_command(sample.payload.to_bytes())
        except Exception as exc:
            self._fail(exc, "a joint command", egm_thread=False)

    def _take_command(self, data: bytes) -> None:
        try:
            received = decode_joint_command(data)
        except RefusedCommand as exc:
            self._refuse(str(exc), exc.source, exc.seq)
            return
        except MessageError as exc:
            self._refuse(str(exc))
            return
        command = received.command
        if self._winding_down:
            self._refuse(f"JointCommand #{received.seq}: the bridge is stopping",
                         received.source, received.seq)
            return
        if not self._from_followed_source(received):
            return
        problem = self.player.guard.admits(command.positions, command.velocities)
        if problem is not None:
            self._refuse(f"JointCommand #{received.seq} from {received.source or '?'}: {problem}",
                         received.source, received.seq)
            return
        with self._lock:
            now = time.monotonic()
            for player in self.players.values():
                player.add(received, now)
            self._arrived.notify_all()

    def _from_followed_source(self, received) -> bool:
        """Whether a command comes from the one source the bridge follows. The first source
        is followed; another is refused and counted (``commands_foreign``, an event for each
        new one) until the followed one has been silent beyond the watchdog: a hand-over is
        a publisher that starts after the watchdog stopped the last."""
        with self._lock:
            source, now = received.source, time.monotonic()
            if self._source is None or source == self._source or (
                    now - self.player.last_arrival > self.config.bridge.watchdog):
                if self._source is not None and source != self._source:
                    self.player.events.append(f"commands handed over from {self._source} to "
                                              f"{source or '?'} after its silence")
                self._source = source
                return True
            self.counts["commands_foreign"] += 1
            if source not in self._foreign_sources:
                self._foreign_sources.add(source)
                self.player.events.append(
                    f"refused joint commands from a second source {source or '?'} while "
                    f"following {self._source or '?'}")
            return False

    def wind_down(self, timeout: float = STOP_TIMEOUT) -> bool:
        """Brings the robot to rest before the bridge goes away: no command is taken any
        more, every player stops on a jerk-limited stop, and this returns once each holds
        (True), or when the controller is not being served (nothing moves it) or after
        ``timeout`` [s] (False)."""
        with self._lock:
            self._winding_down = True
            for player in self.players.values():
                player.halt("the bridge is stopping")
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and self.serving:
            with self._lock:
                if all(p.state in (HOLDING, WAITING) for p in self.players.values()):
                    return True
            last = self._sessions.last(ROBOT)
            if last is None or time.monotonic() - last[0] > QUIET:
                return False
            time.sleep(self.config.egm.cycle)
        return False

    def _refuse(self, why: str, source: str = "", seq: int = 0) -> None:
        """Counts a refused command; one whose publisher and number are known has its number
        taken, so the publisher's next command does not count as following a loss."""
        with self._lock:
            self.counts["commands_refused"] += 1
            self.player.events.append(f"refused a joint command: {why}")
            if seq:
                for player in self.players.values():
                    player.refused(source, seq)

    def _fail(self, exc: BaseException, what: str, egm_thread: bool = True) -> None:
        """An exception caught while serving ``what``: counted, kept as the fault, and every
        player stopped (the robot comes to rest and holds until fresh commands). On the EGM
        thread, the next reply of each channel is made ready without the planner, braking
        from the last reference the controller was sent (the player may be a cycle ahead)."""
        why = f"internal error serving {what}: {type(exc).__name__}: {exc}"
        with self._lock:
            self.counts["internal_errors"] += 1
            self.fault = why
            references = {}
            for channel, player in self.players.items():
                player.fail(why)
                if egm_thread and channel in self._sent:
                    references[channel] = player.brake_from(*self._sent[channel])
        for channel, reference in references.items():
            self._references[channel] = (reference.positions, reference.velocities)
            self._prepared[channel] = self._prepare(channel)

    # -- EGM side -------------------------------------------------------------------------

    def _serve(self) -> None:
        if not self.config.egm.lockstep:  # simulated time needs no deadline
            request_realtime(self.config.bridge.realtime_priority, "bridge")
        period = 1.0 / self.config.bridge.status_hz
        next_status = time.monotonic()
        failures = 0
        listen_after = 0.0
        while not self._stop.is_set():
            try:
                # The controller's own socket first, then at most FOREIGN_BATCH of the others;
                # after a full batch the others wait half a cycle: a flood of foreign
                # datagrams neither delays a reply by more than a batch nor takes the CPU
                # (the kernel drops what overflows the shared socket's buffer).
                bound = {sock: channel for channel, sock in self._bound.items()}
                now = time.monotonic()
                listeners = ({sock: channel for channel, sock in self._sockets.items()}
                             if now >= listen_after else {})
                wait = 0.02 if listeners else max(min(listen_after - now, 0.02), 0.0)
                readable, _, _ = select.select([*bound, *listeners], [], [], wait)
                for sock in readable:
                    if sock in bound:
                        self._drain(sock, bound[sock])
                for sock in readable:
                    if sock in listeners and self._drain(sock, listeners[sock], FOREIGN_BATCH):
                        listen_after = time.monotonic() + self.config.egm.cycle / 2
                now = time.monotonic()
                if now >= next_status:
                    next_status = now + period
                    self._publish_status()
                failures = 0
            except Exception as exc:
                self._fail(exc, "the controller")
                failures += 1
                if failures >= FAILURES_TO_END:
                    self.fault = f"the EGM thread ended after {failures} failures in a row: " + (
                        self.fault)
                    return
                self._stop.wait(self.config.egm.cycle)

    def _drain(self, sock: socket.socket, channel: str, limit: int | None = None) -> bool:
        """Handles the datagrams waiting on ``sock`` (at most ``limit`` of them); True when
        it stopped at the limit."""
        count = 0
        while limit is None or count < limit:
            count += 1
            try:
                data, ancillary, _, address = sock.recvmsg(65535, 64)
            except (BlockingIOError, InterruptedError):
                return False
            except OSError:
                return False
            received_ns = None
            for level, kind, payload in ancillary:
                if level == socket.SOL_SOCKET and kind == SO_TIMESTAMPNS and len(payload) >= 16:
                    seconds, nanoseconds = _TIMESPEC.unpack_from(payload)
                    received_ns = seconds * 1_000_000_000 + nanoseconds
            self._handle(sock, channel, data, address, received_ns or time.time_ns())
        return True

    def _handle(self, sock: socket.socket, channel: str, data: bytes, address,
                received_ns: int) -> None:
        """Answers one datagram. The reply was prepared when the previous one was answered, so
        the answer costs a decode and a send; the bookkeeping and the next reply follow."""
        if not self._sessions.belongs(channel, address):
            self.counts["dropped_foreign"] += 1
            return
        try:
            decoded = decode_robot(data)
        except MessageError:
            self.counts["dropped_malformed"] += 1
            return
        seqno = decoded.header.seqno
        verdict = self._sessions.classify(channel, address, seqno)
        self.counts["controller_messages"] += 1
        if verdict == STALE:
            self.counts["dropped_stale"] += 1
            return
        # Nothing unverified is answered, taken or published: the values first.
        try:
            message = robot_values(decoded)
        except MessageError:
            self.counts["dropped_malformed"] += 1
            return
        silent = self._silent(channel)
        problem = self._implausible(channel, message, silent)
        if problem is not None:
            self.counts["dropped_implausible"] += 1
            if self.counts["dropped_implausible"] == 1 or verdict != SAME:
                self.player.events.append(f"EGM from port {address[1]} on {channel} not "
                                          f"believed ({verdict}): {problem}")
            return
        self._sessions.accept(channel, address, seqno)
        self._bind(channel, address)
        if verdict == NEW_PORT:
            self.player.events.append(f"controller now at port {address[1]} on {channel}: "
                                      "a new session")
        if verdict in (NEW_PORT, RESTARTED):
            if silent:
                # A new session after the controller's timeout: it has ended the last one and
                # holds the robot; start from where it says the robot is.
                self._restart()
            else:
                # Renumbered while it was streaming: the robot is where the references took
                # it, so they go on from there, without a jump.
                self.player.events.append(f"controller on {channel} numbering again from "
                                          f"{seqno}: the references go on")
        reply = self._prepared.pop(channel, None)
        if self.config.egm.lockstep and channel in self.players:
            # Simulated time: this cycle is answered once the commands cover it (or, after
            # LOCKSTEP_WAIT, as the player would answer a dry buffer: with a stop).
            player = self.players[channel]
            with self._arrived:
                self._arrived.wait_for(player.covers_next, timeout=LOCKSTEP_WAIT)
            reply = None
        if reply is None:
            # The first message of this channel (or lockstep): the reply is built now.
            self._take_feedback(message, channel)
            if channel in self.players:
                self._advance(channel)
            reply = self._prepare(channel)
            message_taken = True
        else:
            message_taken = False
        data, positions, speeds = reply
        try:
            self._sockets[channel].sendto(data, address)
        except OSError:
            return
        self._sent[channel] = (positions, speeds)
        self.counts["replies"] += 1
        self.latency.add((time.time_ns() - received_ns) * 1e-9)
        if not message_taken:
            self._take_feedback(message, channel)
        if channel == ROBOT:
            self._publish_state(message)
        if self.config.egm.lockstep:
            return
        if channel in self.players:
            self._advance(channel)
        self._prepared[channel] = self._prepare(channel)

    def _bind(self, channel: str, address: tuple[str, int]) -> None:
        """The channel's controller heard on a socket connected to it (made, or moved to a
        new port), so that its datagrams do not queue behind anyone else's."""
        bound = self._bound.get(channel)
        if bound is not None and self._bound_to.get(channel) == address:
            return
        if bound is not None:
            bound.close()
        own = self._sockets[channel].getsockname()
        self._bound[channel] = _udp_server(own[0], own[1], address)
        self._bound_to[channel] = address

    def close(self) -> None:
        super().close()
        for sock in self._bound.values():
            sock.close()
        self._bound.clear()

    def _silent(self, channel: str) -> bool:
        """Whether the channel has taken nothing for the controller's timeout (or ever)."""
        last = self._sessions.last(channel)
        return last is None or time.monotonic() - last[0] > egm_session.PEER_SILENCE

    def _implausible(self, channel: str, message: ControllerMessage, silent: bool) -> str | None:
        """Why the robot cannot have sent ``message`` (None if it can). Within a session, or
        renumbered while streaming, each axis it reports is within what the axis can travel
        at full speed since the last message taken (a cycle at least; never by its own
        numbering, which a sender chooses); after the controller's timeout (a new session, or
        the old one resumed) it starts where the last one left the robot: between its last
        feedback and the last reference, within NEW_SESSION_SLACK. Before anything is known,
        anything is."""
        known = self._feedback
        if channel == ROBOT and message.joints is not None:
            reported = np.full(7, math.nan)
            reported[1:] = message.joints
        else:
            reported = np.full(7, math.nan)
        if message.track is not None:
            reported[0] = message.track
        both = np.isfinite(reported) & np.isfinite(known)
        if not both.any():
            return None
        last = self._sessions.last(channel)
        if silent:
            sent = self._sent.get(channel, (known, None))[0]
            low, high = np.fmin(known, sent), np.fmax(known, sent)
            off = np.maximum(np.maximum(low - reported, reported - high), 0.0)
            reach = np.full(7, NEW_SESSION_SLACK)
        else:
            # A cycle at least: in lockstep a controller cycle takes less than its own time.
            elapsed = 0.0 if last is None else time.monotonic() - last[0]
            off = np.abs(reported - known)
            reach = self._v_reach * max(elapsed, self.config.egm.cycle) + POSITION_SLACK
        beyond = both & (off > reach)
        if not beyond.any():
            return None
        axis = int(np.argmax(np.where(beyond, off - reach, -np.inf)))
        name = "track" if axis == 0 else f"joint {axis}"
        return (f"{name} at {reported[axis]:.4f}, {off[axis]:.4f} from where the robot can be "
                f"(at most {reach[axis]:.4f})")

    def _restart(self) -> None:
        self._prepared.clear()
        self._sent.clear()
        self._references.clear()
        self._feedback[:] = math.nan
        with self._lock:
            for player in self.players.values():
                player.restart()

    def _take_feedback(self, message: ControllerMessage, channel: str) -> None:
        if message.joints is not None and channel == ROBOT:
            self._feedback[1:] = message.joints
        if message.track is not None:
            self._feedback[0] = message.track

    def _advance(self, channel: str) -> None:
        """The reference of ``channel`` for the controller's next cycle (expected one cycle
        from now); none until every axis has reported where it is. In lockstep the
        reference is made for the cycle being answered."""
        if np.isfinite(self._feedback).all():
            with self._lock:
                reference = self.players[channel].next(time.monotonic() + self.config.egm.cycle,
                                                       self._feedback)
            self._references[channel] = (reference.positions, reference.velocities)

    def _prepare(self, channel: str) -> tuple[bytes, np.ndarray, np.ndarray]:
        """The next reply of ``channel`` and the reference it carries: the current reference,
        or, before there is one (the first message, or the track's channel not heard from
        yet), the reported position at rest."""
        reference = self._references.get(channel)
        if reference is None:
            positions, speeds = np.nan_to_num(self._feedback), np.zeros(7)
        else:
            positions, speeds = reference
        self._seq[channel] += 1
        data = sensor_bytes(self._seq[channel], self._clock_ms(), positions, speeds, channel,
                            self.config.egm.track)
        return data, positions, speeds

    def _clock_ms(self) -> int:
        return int((time.monotonic() - self._t0) * 1000)

    # -- publications ---------------------------------------------------------------------

    def _publish_state(self, message: ControllerMessage) -> None:
        state = self._stampers["state"].stamp(JointState())
        state.controller_time = 0.0 if message.time is None else message.time
        state.positions.extend(_zero_unknown(self._feedback.tolist()))
        if message.planned_joints is not None:
            track = self._feedback[0] if message.planned_track is None else message.planned_track
            state.planned.extend(_zero_unknown([float(track), *message.planned_joints.tolist()]))
        state.motors_on = message.motors_on
        state.mci_state = message.mci_state
        state.rapid_state = message.rapid_state
        self._publishers["state"].put(state.SerializeToString())

    def status(self) -> BridgeStatus:
        """The bridge's status now (also what it publishes)."""
        status = BridgeStatus()
        with self._lock:
            player = self.player
            status.state = player.state
            status.commands = player.counts["commands"]
            status.commands_late = player.counts["commands_late"]
            status.commands_lost = player.counts["commands_lost"]
            for key in ("limit_stops", "watchdog_stops", "underruns", "clearance_stops"):
                setattr(status, key, sum(p.counts[key] for p in self.players.values()))
            status.fault = self.fault
            status.source = self._source or ""
            age = time.monotonic() - player.last_arrival
            status.command_age_ms = age * 1000 if math.isfinite(age) else -1.0
            status.events.extend(player.events)
            for key, value in self.counts.items():
                setattr(status, key, value)
        status.reply_p50_us, status.reply_p99_us, status.reply_max_us = (
            v * 1e6 for v in self.latency.summary())
        return status

    def _publish_status(self) -> None:
        status = self._stampers["status"].stamp(self.status())
        self._publishers["status"].put(status.SerializeToString())
