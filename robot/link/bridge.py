"""The EGM bridge: joint commands from Zenoh in, EGM to the robot controller out.

The bridge is EGM's "sensor": a UDP server that answers every ``EgmRobot`` the controller
sends (every 4 ms) with an ``EgmSensor`` at once, from the reference player's buffer; Zenoh
arrivals only fill that buffer, on their own thread, so no reply ever waits on the network.
Only datagrams the bridge believes are served (:mod:`robot.link.egm_admission`: the
controller's, in its session, with feedback its robot can have reached; the others dropped
and counted), heard on sockets that keep a flood from queueing ahead of them
(:mod:`robot.link.egm_sockets`). Joint commands come from one source at a time
(:mod:`robot.link.command_source`); those outside the cell's working or speed limits are
refused whole; every reference passes the player's limit guard and clearance guard.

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
import socket
import threading
import time

import numpy as np
import zenoh

from robot.cell import Cell
from robot.errors import MessageError
from robot.link.command_source import CommandSource
from robot.link.config import LinkConfig
from robot.link.egm import ROBOT, TRACK, ControllerMessage, sensor_bytes
from robot.link.egm_admission import Admission
from robot.link.egm_session import NEW_PORT, RESTARTED
from robot.link.egm_sockets import FOREIGN_BATCH, ChannelSockets, receive
from robot.link.latency import LatencyHistogram
from robot.link.messages import BridgeStatus, JointState, Stamper, decode_joint_command
from robot.link.realtime import request_realtime
from robot.link.reference_player import HOLDING, WAITING, ReferencePlayer
from robot.link.service import LinkService
from robot.link.zenoh_session import Keys, open_session
from robot.model.kinematics import RobotModel

LOCKSTEP_WAIT = 0.5
"""Longest a lockstep reply waits for the commands to cover its cycle [s, wall clock]."""
STOP_TIMEOUT = 5.0
"""Longest the bridge waits for the robot to come to rest when asked to stop [s]."""
QUIET = 0.1
"""A controller not heard for this long [s] is not being served: a stop waits no longer."""
FAILURES_TO_END = 250
"""This many failed rounds of the EGM thread in a row (a cycle's wait apart: about a second)
end it: the fault is not passing, and ``robocue bridge`` exits on it."""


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
        self._admission = Admission(config.egm, cell, config.bridge.speed_tolerance)
        self._channels = ChannelSockets(config.egm.cycle)
        self._source = CommandSource(config.bridge.watchdog)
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
        self._publishers: dict[str, object] = {}
        self._stampers = {"state": Stamper(), "status": Stamper()}
        self._t0 = time.monotonic()

    # -- life cycle -----------------------------------------------------------------------

    def _open(self) -> None:
        egm = self.config.egm
        self._channels.open(ROBOT, egm.bridge_address, egm.bridge_port)
        if egm.track == "own":
            self._channels.open(TRACK, egm.bridge_address, egm.track_port)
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
        except MessageError as exc:  # a RefusedCommand names its publisher and number
            self._refuse(str(exc), getattr(exc, "source", ""), getattr(exc, "seq", 0))
            return
        command = received.command
        with self._lock:  # one source at a time (robot.link.command_source)
            taken, event = self._source.admits(received.source,
                                               time.monotonic() - self.player.last_arrival)
            self.counts["commands_foreign"] = self._source.refused
            if event is not None:
                self.player.events.append(event)
        if not taken:
            return
        problem = self.player.guard.admits(command.positions, command.velocities)
        if problem is not None:
            self._refuse(f"JointCommand #{received.seq} from {received.source or '?'}: {problem}",
                         received.source, received.seq)
            return
        with self._lock:  # no command taken once the bridge is stopping
            stopping = self._winding_down
            for player in () if stopping else self.players.values():
                player.add(received, time.monotonic())
            self._arrived.notify_all()
        if stopping:
            self._refuse(f"JointCommand #{received.seq}: the bridge is stopping",
                         received.source, received.seq)

    def wind_down(self, timeout: float = STOP_TIMEOUT) -> bool:
        """Brings the robot to rest before the bridge goes away (no more commands taken, a
        jerk-limited stop): True once every player holds; False if the controller is not
        served (nothing moves it) or after ``timeout`` [s]."""
        with self._lock:
            self._winding_down = True
            for player in self.players.values():
                player.halt("the bridge is stopping")
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and self.serving:
            with self._lock:
                if all(p.state in (HOLDING, WAITING) for p in self.players.values()):
                    return True
            heard = self._admission.last_heard(ROBOT)
            if heard is None or time.monotonic() - heard > QUIET:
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
        while not self._stop.is_set():
            try:
                bound, shared = self._channels.wait(0.02)
                for sock, channel in bound:
                    self._drain(sock, channel)
                for sock, channel in shared:
                    if self._drain(sock, channel, FOREIGN_BATCH):
                        self._channels.pause_shared()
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
            datagram = receive(sock)
            if datagram is None:
                return False
            data, address, received_ns = datagram
            self._handle(sock, channel, data, address, received_ns)
        return True

    def _handle(self, sock: socket.socket, channel: str, data: bytes, address,
                received_ns: int) -> None:
        """Answers one datagram it believes. The reply was prepared when the previous one was
        answered: the answer costs the judgement (a decode, its values, the check) and a send;
        the bookkeeping and the next reply follow."""
        judged = self._admission.judge(channel, address, data, self._feedback,
                                       self._sent.get(channel, (None,))[0])
        self.counts["controller_messages"] += judged.controller
        if judged.dropped:
            self.counts[judged.dropped] += 1
            if judged.event:
                self.player.events.append(judged.event)
            return
        self._admission.accept(channel, address, judged)
        self._channels.bind(channel, address)
        verdict, message, silent, seqno = judged.kind, judged.message, judged.silent, judged.seqno
        if verdict == NEW_PORT:
            self.player.events.append(f"controller now at port {address[1]} on {channel}: "
                                      "a new session")
        if self._admission.moved() is not None:
            verdict = RESTARTED  # a new session from where the robot was moved to
            self.player.events.append(f"controller on {channel} back with the robot moved: "
                                      "believed after steady feedback")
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
        if not self._channels.send(channel, data, address):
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

    def close(self) -> None:
        super().close()
        self._channels.close()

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
        """The joint state of ``message``, once every axis has reported (none claims a position
        not known; every value the controller sent is finite)."""
        if not np.isfinite(self._feedback).all():
            return
        state = self._stampers["state"].stamp(JointState())
        state.controller_time = 0.0 if message.time is None else message.time
        state.positions.extend(self._feedback.tolist())
        if message.planned_joints is not None:
            track = self._feedback[0] if message.planned_track is None else message.planned_track
            state.planned.extend([float(track), *message.planned_joints.tolist()])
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
            status.source = self._source.followed or ""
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
