"""``robocue motion``: the cueing and robot-motion stages as a process of their own, for a
chain spread over hosts. It takes aircraft states from Zenoh (``aircraft/state``, published
by ``robocue fly --publish`` or any simulator speaking the schema), runs each through the
motion chain and publishes the joint commands (``joints/command``) for the bridge.

Samples are taken in order from a queue the Zenoh callback fills, so a slow frame delays
the next rather than dropping it. The queue holds about a second of frames: when it is full
the oldest is dropped and counted, so a flood or a stalled step never leaves the robot
playing motion seconds behind the aircraft. A state that does not decode (a non-finite ``t``
among them) is counted as refused; one whose ``t`` is not later than the last one taken
(replayed, reordered) is counted as stale, one more than a second later as a jump; all are
skipped, but a second of states in a row off the clock is a simulator that started its
clock again, and the chain follows it from there (counted as retimed).
"""

from __future__ import annotations

import threading
import time
from collections import deque

import zenoh

from aircraft.flight_model import FRAME_RATE
from pipeline.chain.motion_chain import MotionChain
from robot.errors import MessageError
from robot.link.command_publisher import JointCommandPublisher
from robot.link.config import LinkConfig
from robot.link.messages import decode_aircraft_state
from robot.link.zenoh_session import Keys, close_session, open_session


class FrameQueue:
    """A first-in first-out queue of at most ``capacity`` payloads, filled by one thread and
    emptied by another: a payload put into a full queue pushes the oldest out, and
    ``dropped`` counts those."""

    def __init__(self, capacity: int):
        self._items: deque[bytes] = deque(maxlen=capacity)
        self._arrived = threading.Condition()
        self.dropped = 0

    def put(self, item: bytes) -> None:
        with self._arrived:
            if len(self._items) == self._items.maxlen:
                self.dropped += 1
            self._items.append(item)
            self._arrived.notify()

    def get(self, timeout: float) -> bytes | None:
        """The oldest payload, or None when nothing came within ``timeout`` [s]."""
        with self._arrived:
            if not self._items:
                self._arrived.wait(timeout)
            return self._items.popleft() if self._items else None


class StateClock:
    """Which aircraft states the chain takes, by their time t [s]: later than the last one
    taken, by at most ``max_step`` more than the wall time since it was taken (a network
    outage lets the flight's clock run on); ``retime_after`` states in a row that are not
    make the next one the start of a new clock."""

    def __init__(self, max_step: float = 1.0, retime_after: int = FRAME_RATE):
        self.max_step = max_step
        self.retime_after = retime_after
        self.last: float | None = None
        self._taken_at = 0.0
        self._off = 0

    def judge(self, t: float, now: float | None = None) -> str:
        """'taken', 'retimed' (taken, as the start of a new clock), 'stale' or 'jump'; now
        [s, monotonic] is when the state arrived."""
        now = time.monotonic() if now is None else now
        verdict = "taken"
        if self.last is not None and not (
                self.last < t <= self.last + self.max_step + (now - self._taken_at)):
            self._off += 1
            if self._off <= self.retime_after:
                return "stale" if t <= self.last else "jump"
            verdict = "retimed"
        self._off = 0
        self.last, self._taken_at = t, now
        return verdict


def serve_motion(config: LinkConfig, chain: MotionChain, stop: threading.Event,
                 ready=None) -> dict:
    """Runs until ``stop`` is set; returns the counters: frames published, states refused
    (undecodable), stale (not later than the last taken), jump (too far ahead of it),
    retimed (the first state of a new clock) and dropped (pushed out of a full queue)."""
    keys = Keys.of(config)
    session = open_session(config)
    samples = FrameQueue(FRAME_RATE)  # a second of frames
    counts = {"frames": 0, "refused": 0, "stale": 0, "jump": 0, "retimed": 0, "dropped": 0}

    def on_state(sample: zenoh.Sample) -> None:
        samples.put(sample.payload.to_bytes())

    publisher = JointCommandPublisher(session, keys, "motion", lossless=True)
    subscriber = session.declare_subscriber(keys.aircraft_state, on_state)
    clock = StateClock()
    if ready is not None:
        ready()
    try:
        while not stop.is_set():
            data = samples.get(timeout=0.1)
            if data is None:
                continue
            try:
                aircraft = decode_aircraft_state(data)
            except MessageError:
                counts["refused"] += 1
                continue
            verdict = clock.judge(aircraft.t)
            if verdict in ("stale", "jump"):
                counts[verdict] += 1
                continue
            if verdict == "retimed":
                counts["retimed"] += 1
            frame = chain.step(aircraft)
            publisher.put(frame.motion.command)
            counts["frames"] += 1
    finally:
        close_session(session, (subscriber, publisher))
    counts["dropped"] = samples.dropped
    return counts
