"""``robocue fly --publish``: every frame's aircraft state on Zenoh, for ``robocue motion``.

The flight waits (at most :data:`MATCH_WAIT`) until a subscriber of the key is known to the
publisher's session before its first frame: Zenoh's sessions find each other after they
open, and a flight that started publishing at once would send its first frames to nobody,
even with the motion process already listening.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import zenoh

from aircraft.sample import AircraftSample
from robot.link.config import load_link
from robot.link.messages import Stamper, encode_aircraft_state
from robot.link.zenoh_session import Keys, open_session

MATCH_WAIT = 10.0
"""How long the flight waits for a subscriber before its first frame [s]; without one, it
goes on."""


class AircraftPublisher:
    """Publishes each frame's sample on the link's aircraft-state key, blocking rather than
    dropping one (the motion process needs every frame)."""

    def __init__(self, link_path: Path | None):
        config = load_link(link_path)
        self._session = open_session(config)
        self._publisher = self._session.declare_publisher(
            Keys.of(config).aircraft_state, express=True,
            congestion_control=zenoh.CongestionControl.BLOCK)
        self._stamper = Stamper()

    def wait_for_subscriber(self, timeout: float = MATCH_WAIT) -> bool:
        """Waits until a subscriber of the aircraft-state key is matched, at most ``timeout``
        [s]; whether one was (without one, a line on stderr says so)."""
        deadline = time.monotonic() + timeout
        while not self._publisher.matching_status.matching:
            if time.monotonic() >= deadline:
                print(f"robocue fly: no subscriber of {self._publisher.key_expr} after "
                      f"{timeout:g} s; publishing anyway", file=sys.stderr)
                return False
            time.sleep(0.02)
        return True

    def frame(self, sample: AircraftSample, _phase: str) -> None:
        self._publisher.put(encode_aircraft_state(sample, self._stamper))

    def close(self) -> None:
        self._publisher.undeclare()
        self._session.close()
