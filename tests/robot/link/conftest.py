"""The bridge the bridge's tests run against: started on free loopback ports, closed after."""

import pytest

from tests.robot.link.bridge_support import make_bridge


@pytest.fixture()
def bridge(tmp_path):
    bridge = make_bridge(tmp_path)
    bridge.start()
    yield bridge
    bridge.close()
