"""A scripted pilot for ``robocue live`` without a person: the controls a take-off needs,
published on Zenoh as cockpit hardware would (the live tests and ``tools/bench_live.py``
fly with it)."""

from __future__ import annotations

import threading
import time

from robot.link.messages import PilotControls, Stamper


class ScriptedPilot:
    """A pilot publishing controls on ``pilot/controls`` at 50 Hz from its own Zenoh session
    (as cockpit hardware would): idle with the brakes on for 2 s, full throttle, brakes off,
    a gentle pull from 14 s; then each (time [s], command) of ``commands`` once. Its times
    count from when the flight's side is known to hear it (at most ``CONNECT_WAIT`` after
    :meth:`start`), so that a busy host, slow to connect the sessions, flies the same script."""

    CONNECT_WAIT = 30.0

    def __init__(self, link, commands=((30.0, "pause"), (36.0, "resume"))):
        self._link = link
        self._commands = commands
        self._stop = threading.Event()
        self._heard = threading.Event()
        self._thread = threading.Thread(target=self._fly, name="scripted-pilot", daemon=True)

    def start(self) -> "ScriptedPilot":
        """Starts publishing; returns once a subscriber of the controls is matched (or after
        ``CONNECT_WAIT`` seconds without one)."""
        self._thread.start()
        self._heard.wait(self.CONNECT_WAIT)
        return self

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=10)

    def _fly(self) -> None:
        from robot.link.config import load_link
        from robot.link.zenoh_session import open_session

        try:
            self._publish(open_session(load_link(self._link.link_file("pilot"))))
        finally:
            self._heard.set()  # a session that did not open keeps no one waiting

    def _publish(self, session) -> None:
        publisher = session.declare_publisher(self._link.keys.pilot_controls)
        try:
            deadline = time.monotonic() + self.CONNECT_WAIT
            while not publisher.matching_status.matching and time.monotonic() < deadline:
                time.sleep(0.02)
            self._heard.set()
            stamper, start, sent = Stamper(), time.monotonic(), set()
            while not self._stop.is_set():
                t = time.monotonic() - start
                message = stamper.stamp(PilotControls())
                message.throttle.append(1.0 if t > 1 else 0.0)
                message.brakes = 1.0 if t < 2 else 0.0
                message.elevator = -0.25 if t > 14 else 0.0
                message.gear_down = True
                for at, command in self._commands:
                    if t >= at and command not in sent:
                        message.command = command
                        sent.add(command)
                publisher.put(message.SerializeToString())
                time.sleep(0.02)
        finally:
            publisher.undeclare()
            session.close()
