"""The mock controller: stands in for the IRC5 in tests and on a desk without a robot.

It is EGM's client, as the controller is: every cycle (4 ms, or 4.032 ms like a real IRC5)
it sends an ``EgmRobot`` per channel with feedback, planned, motor, MCI and RAPID state,
whether or not the sensor answers, and takes the newest ``EgmSensor`` reply as the servo's
reference (:mod:`robot.link.mock.servo_model`). It keeps the statistics a commissioning engineer looks
at (missed and late replies, tracking error, largest jump, faults) and publishes them on
``controller/status``; ``mock/control`` drives it like a teach pendant: motors on/off, RAPID
stop and start, restart.

States, as the controller reports them: motors on or off; MCI running (EGM active), stopped
(RAPID stopped, or the sensor silent beyond the communication timeout) or error (a motion
fault: motors off until restarted).
"""

from __future__ import annotations

import select
import socket
import threading
import time

import numpy as np
import zenoh

from robot.cell import Cell
from robot.errors import MessageError, RobotError
from robot.link.config import LinkConfig
from robot.link.egm import ROBOT, TRACK, parse_sensor, robot_bytes
from robot.link.messages import ControllerStatus, MockControl, Stamper, decode
from robot.link.mock.servo_model import ServoModel
from robot.link.realtime import request_realtime
from robot.link.service import LinkService
from robot.link.zenoh_session import Keys, open_session

ACTIONS = ("motors_on", "motors_off", "rapid_start", "rapid_stop", "restart")


class MockController(LinkService):
    """An IRC5 under EGM for ``cell``. :meth:`start` runs it on a thread of its own."""

    thread_name = "mock-irc5"

    def __init__(self, config: LinkConfig, cell: Cell, with_zenoh: bool = True,
                 start: np.ndarray | None = None):
        """``start``: where the robot stands (seven SI axes; None: the cell's neutral)."""
        super().__init__()
        self.config = config
        self.cell = cell
        self.settings = config.mock
        self.servo = ServoModel(cell, config.mock, start)
        self.keys = Keys.of(config)
        self.with_zenoh = with_zenoh
        self.motors_on = True
        self.mci_state = "running"
        self.rapid_state = "running"
        self.stats = {"cycles": 0, "replies": 0, "missed_replies": 0, "late_replies": 0,
                      "faults": 0, "sessions": 1, "malformed_replies": 0, "dropped_foreign": 0,
                      "overruns": 0}
        self.fault = ""
        self._lock = threading.Lock()
        self._targets: dict[str, tuple[str, int]] = {}
        self._seq = {ROBOT: 0, TRACK: 0}
        self._publisher = None
        self._stamper = Stamper()
        self._t0 = time.monotonic()
        self._last_reply = time.monotonic()
        self._pending: dict[str, object] = {}
        self._accepted_seq: dict[str, int] = {}
        self._applied_seq: dict[str, int] = {}

    # -- life cycle -----------------------------------------------------------------------

    def _open(self) -> None:
        egm = self.config.egm
        channels = {ROBOT: egm.bridge_port}
        if egm.track == "own":
            channels[TRACK] = egm.track_port
        try:
            for channel, port in channels.items():
                # From the controller's own port when the link names one (each channel's
                # socket connected to its bridge port, so the replies reach the right one).
                sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                self._sockets[channel] = sock
                if egm.controller_port:
                    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEPORT, 1)
                sock.bind((egm.controller_address, egm.controller_port))
                if egm.controller_port:
                    sock.connect((egm.bridge_address, port))
                sock.setblocking(False)
                self._targets[channel] = (egm.bridge_address, port)
        except OSError as exc:
            raise RobotError(f"mock controller: cannot open its UDP socket: {exc.strerror}") from None
        if self.with_zenoh:
            self._session = open_session(self.config)
            self._publisher = self._session.declare_publisher(
                self.keys.controller_status, congestion_control=zenoh.CongestionControl.DROP)
            self._entities = [self._publisher, self._session.declare_subscriber(
                self.keys.mock_control, self._on_control)]

    # -- teach pendant --------------------------------------------------------------------

    def _on_control(self, sample: zenoh.Sample) -> None:
        try:
            message = decode(MockControl, sample.payload.to_bytes())
        except MessageError:
            return
        if message.action in ACTIONS:
            self.act(message.action)

    def act(self, action: str) -> None:
        """motors_on, motors_off, rapid_start (a new EGM session), rapid_stop, restart (a
        warm start: fault cleared, motors on, a new EGM session from where the robot is)."""
        with self._lock:
            if action == "motors_off":
                self.motors_on = False
                self.servo.hold()
            elif action == "motors_on" and not self.servo.fault:
                self.motors_on = True
            elif action == "rapid_stop":
                self.rapid_state, self.mci_state = "stopped", "stopped"
                self.servo.hold()
            elif action == "rapid_start" and not self.servo.fault and self.motors_on:
                self._new_session()
            elif action == "restart":
                self.servo.reset(self.servo.position)
                self.fault = ""
                self.motors_on = True
                self._new_session()

    def _new_session(self) -> None:
        self.rapid_state, self.mci_state = "running", "running"
        self.stats["sessions"] += 1
        self._last_reply = time.monotonic()

    # -- the controller cycle -------------------------------------------------------------

    def _serve(self) -> None:
        if not self.config.egm.lockstep:  # simulated time needs no deadline
            request_realtime(self.settings.realtime_priority, "mock-robot")
        cycle = self.settings.cycle
        deadline = time.monotonic()
        next_status = deadline
        status_period = 1.0 / self.settings.status_hz
        lockstep = self.config.egm.lockstep
        while not self._stop.is_set():
            with self._lock:
                self._send_all()
            deadline += cycle
            if lockstep:
                # Simulated time: the next cycle starts as soon as this one is answered.
                self._collect_until(time.monotonic() + self.settings.comm_timeout, until_answered=True)
                deadline = time.monotonic()
            else:
                self._collect_until(deadline)
            with self._lock:
                self._end_cycle()
            now = time.monotonic()
            if not lockstep and now > deadline + cycle:
                # Behind by more than a cycle (the host stalled): start again from now.
                self.stats["overruns"] += 1
                deadline = now
            if self._publisher is not None and now >= next_status:
                self._publish_status()
                next_status = now + status_period

    def _send_all(self) -> None:
        self._pending = {}
        if self.rapid_state != "running" and self.mci_state != "error":
            return  # EGM stopped: the controller streams nothing until RAPID starts again
        if self.config.egm.lockstep:
            clock = self.stats["cycles"] * self.settings.cycle  # simulated time
        else:
            clock = time.monotonic() - self._t0
        tm = int(clock * 1000)
        for channel, sock in self._sockets.items():
            self._seq[channel] += 1
            data = robot_bytes(self._seq[channel], tm, self.servo.position, self.servo.planned,
                               self.motors_on, self.mci_state, self.rapid_state, clock, channel,
                               self.config.egm.track)
            try:
                sock.sendto(data, self._targets[channel])
            except OSError:
                continue
            self._pending[channel] = None
        self.stats["cycles"] += 1

    def _collect_until(self, deadline: float, until_answered: bool = False) -> None:
        """Takes the replies that arrive before ``deadline``; at the deadline, whatever is
        waiting in the sockets counts too (this process may have been the late one). With
        ``until_answered`` it returns as soon as every channel of this cycle has a reply."""
        sockets = {sock: channel for channel, sock in self._sockets.items()}
        while True:
            if until_answered and self._pending and all(
                    reply is not None for reply in self._pending.values()):
                return
            remaining = deadline - time.monotonic()
            # A lockstep wait for a bridge that is gone looks at the stop now and then.
            readable, _, _ = select.select(list(sockets), [], [], min(max(remaining, 0.0), 0.05))
            if (not readable and remaining <= 0) or self._stop.is_set():
                return
            for sock in readable:
                channel = sockets[sock]
                while True:
                    try:
                        data, address = sock.recvfrom(65535)
                    except (BlockingIOError, InterruptedError, OSError):
                        break
                    if address != self._targets[channel]:
                        # Only the bridge answers EGM; anything else is counted, as the
                        # bridge counts what does not come from the controller.
                        self.stats["dropped_foreign"] += 1
                        continue
                    try:
                        reply = parse_sensor(data)
                    except MessageError:
                        self.stats["malformed_replies"] += 1
                        continue
                    last = self._accepted_seq.get(channel)
                    if last is not None and 0 <= last - reply.seq < 1000:
                        # Older than one already taken (reordered or duplicated): stale.
                        self.stats["late_replies"] += 1
                        continue
                    self._accepted_seq[channel] = reply.seq
                    with self._lock:
                        if channel in self._pending and self._pending[channel] is None:
                            self._pending[channel] = reply
                        else:
                            self.stats["late_replies"] += 1
                            self._pending[channel] = reply  # the newest wins

    def _end_cycle(self) -> None:
        replies = self._pending
        expected = len(self._sockets) if self.mci_state == "running" else 0
        got = [r for r in replies.values() if r is not None]
        if expected:
            if len(got) < expected:
                self.stats["missed_replies"] += 1
            else:
                self.stats["replies"] += 1
        if got:
            self._last_reply = time.monotonic()
        running = self.mci_state == "running" and self.motors_on and self.servo.fault is None
        if running and got:
            position = self.servo.reference.copy()
            speed = self.servo.speed_reference.copy()
            steps = 1
            for channel, reply in replies.items():
                if reply is None:
                    continue
                if reply.joints is not None:
                    position[1:], speed[1:] = reply.joints, reply.joint_speeds
                if reply.track is not None:
                    position[0], speed[0] = reply.track, reply.track_speed
                # How many of the sensor's cycles this reference moved on from the last one
                # taken (it numbers its replies one by one): lost or late replies make it more.
                last = self._applied_seq.get(channel)
                if last is not None and 0 < reply.seq - last < 1000:
                    steps = max(steps, reply.seq - last)
                self._applied_seq[channel] = reply.seq
            fault = self.servo.set_reference(position, speed, steps)
            if fault:
                self._fault(fault)
        if running and time.monotonic() - self._last_reply > self.settings.comm_timeout:
            self.mci_state, self.rapid_state = "stopped", "stopped"
            self.servo.hold()
            self.fault = "communication timeout: EGM stopped"
        fault = self.servo.step()
        if fault:
            self._fault(fault)

    def _fault(self, fault: str) -> None:
        self.stats["faults"] += 1
        self.fault = fault
        self.motors_on = False
        self.mci_state, self.rapid_state = "error", "stopped"

    # -- status ---------------------------------------------------------------------------

    def status(self) -> ControllerStatus:
        status = ControllerStatus()
        with self._lock:
            status.motors_on = self.motors_on
            status.mci_state = self.mci_state
            status.rapid_state = self.rapid_state
            for key in ("cycles", "replies", "missed_replies", "late_replies", "faults", "sessions",
                        "dropped_foreign", "malformed_replies"):
                setattr(status, key, self.stats[key])
            status.max_tracking_error = self.servo.max_tracking_error
            status.max_jump = self.servo.max_jump
            status.fault = self.fault
        return status

    def _publish_status(self) -> None:
        self._publisher.put(self._stamper.stamp(self.status()).SerializeToString())
