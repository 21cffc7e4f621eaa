"""``robocue motion``: the cueing and robot-motion stages as a process of their own, for a
chain spread over hosts. It takes aircraft states from Zenoh (``aircraft/state``, published
by ``robocue fly --publish`` or any simulator speaking the schema), runs each through the
motion chain and publishes the joint commands (``joints/command``) for the bridge.

Samples are taken in order from a queue the Zenoh callback fills, so a slow frame delays
the next rather than dropping it; a state that does not decode is counted and skipped.
"""

from __future__ import annotations

import queue
import threading

import zenoh

from pipeline.chain import MotionChain
from robot.errors import MessageError
from robot.link_config import LinkConfig
from robot.link_messages import Stamper, decode_aircraft_state, encode_joint_command
from robot.zenoh_session import Keys, close_session, open_session


def serve_motion(config: LinkConfig, chain: MotionChain, stop: threading.Event,
                 ready=None) -> dict:
    """Runs until ``stop`` is set; returns the counters."""
    keys = Keys.of(config)
    session = open_session(config)
    samples: queue.Queue = queue.Queue()
    counts = {"frames": 0, "refused": 0}

    def on_state(sample: zenoh.Sample) -> None:
        samples.put(sample.payload.to_bytes())

    publisher = session.declare_publisher(keys.joint_command, express=True,
                                          congestion_control=zenoh.CongestionControl.BLOCK)
    subscriber = session.declare_subscriber(keys.aircraft_state, on_state)
    stamper, source = Stamper(), f"motion-{id(chain)}"
    if ready is not None:
        ready()
    try:
        while not stop.is_set():
            try:
                data = samples.get(timeout=0.1)
            except queue.Empty:
                continue
            try:
                aircraft = decode_aircraft_state(data)
            except MessageError:
                counts["refused"] += 1
                continue
            frame = chain.step(aircraft)
            publisher.put(encode_joint_command(frame.motion.command, stamper, source))
            counts["frames"] += 1
    finally:
        close_session(session, (subscriber, publisher))
    return counts
