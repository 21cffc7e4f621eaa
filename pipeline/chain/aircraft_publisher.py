"""``robocue fly --publish``: every frame's aircraft state on Zenoh, for ``robocue motion``."""

from __future__ import annotations

from pathlib import Path

import zenoh

from aircraft.sample import AircraftSample
from robot.link.config import load_link
from robot.link.messages import Stamper, encode_aircraft_state
from robot.link.zenoh_session import Keys, open_session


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

    def frame(self, sample: AircraftSample, _phase: str) -> None:
        self._publisher.put(encode_aircraft_state(sample, self._stamper))

    def close(self) -> None:
        self._publisher.undeclare()
        self._session.close()
