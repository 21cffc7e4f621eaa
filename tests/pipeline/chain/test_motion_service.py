"""robocue motion: a bounded queue that drops the oldest, and only states later than the
last one taken reach the chain."""

import threading
import time
from types import SimpleNamespace

import numpy as np

from aircraft.sample import AircraftSample, FlightPhase
from pipeline.chain.motion_service import FrameQueue, StateClock, serve_motion
from robot.joint_command import JointCommand
from robot.link.config import load_link
from robot.link.messages import Stamper, encode_aircraft_state
from robot.link.zenoh_session import Keys, close_session, open_session
from tests.robot.link.bridge_support import loopback_link


def test_a_full_queue_drops_its_oldest_and_counts_them():
    frames = FrameQueue(3)
    for number in range(5):
        frames.put(bytes([number]))
    assert frames.dropped == 2
    assert [frames.get(0.0) for _ in range(4)] == [b"\x02", b"\x03", b"\x04", None]


def _state(t: float) -> AircraftSample:
    return AircraftSample(t=t, fx=0.0, fy=0.0, fz=-9.81, p=0.0, q=0.0, r=0.0, pdot=0.0,
                          qdot=0.0, rdot=0.0, phi=0.0, theta=0.0, psi=0.0, lat=0.77, lon=0.45,
                          alt_msl=100.0, alt_agl=0.0, climb_rate=0.0, airspeed=0.0,
                          groundspeed=0.0, mach=0.0, nz=1.0, wow=True, phase=FlightPhase.GROUND)


class _Recorder:
    """A chain that notes the time of every state it is given."""

    def __init__(self):
        self.times: list[float] = []
        self._command = JointCommand(0.0, 0.004, np.zeros((4, 7)), np.zeros((4, 7)),
                                     np.zeros((4, 7)))

    def step(self, sample):
        self.times.append(sample.t)
        return SimpleNamespace(motion=SimpleNamespace(command=self._command))


def test_states_not_later_than_the_last_taken_and_a_non_finite_t_are_skipped(tmp_path):
    path = loopback_link(tmp_path, "ms")
    config = load_link(path)
    keys = Keys.of(config)
    commands = []
    bridge = open_session(config, listen=True)  # where the bridge would be
    simulator = publisher = None
    entities = [bridge.declare_subscriber(keys.joint_command,
                                          lambda s: commands.append(s.payload))]
    chain, stop, ready, result = _Recorder(), threading.Event(), threading.Event(), {}
    motion = threading.Thread(target=lambda: result.update(
        serve_motion(config, chain, stop, ready=ready.set)))
    motion.start()
    try:
        assert ready.wait(10.0)
        simulator = open_session(config)
        publisher = simulator.declare_publisher(keys.aircraft_state)
        stamper = Stamper()
        # Until the first state gets through (the subscription has to reach the publisher).
        warm_up = 0
        deadline = time.monotonic() + 10.0
        while not commands and time.monotonic() < deadline:
            warm_up += 1
            publisher.put(encode_aircraft_state(_state(warm_up * 1e-3), stamper))
            time.sleep(0.02)
        for t in (1.0, 2.0, float("nan"), 1.5, 2.0, 1e9, 3.0):
            publisher.put(encode_aircraft_state(_state(t), stamper))
        while (not chain.times or chain.times[-1] != 3.0) and time.monotonic() < deadline + 10.0:
            time.sleep(0.01)
    finally:
        stop.set()
        motion.join(timeout=10.0)
        if publisher is not None:
            publisher.undeclare()
        close_session(simulator, ())
        close_session(bridge, entities)
    assert [t for t in chain.times if t >= 1.0] == [1.0, 2.0, 3.0]
    assert result["refused"] == 1 and result["stale"] == 2 and result["jump"] == 1
    assert result["dropped"] == 0
    assert result["frames"] == len(chain.times)


def test_a_clock_started_again_is_followed_after_a_second_off_it():
    """A state far ahead is a jump, one behind is stale; a second of states in a row off
    the clock (a simulator restarted at t = 0) and the chain follows the new clock."""
    clock = StateClock(max_step=1.0, retime_after=60)
    assert [clock.judge(t, 0.0) for t in (10.0, 10.5, 1e9, 10.6)] == [
        "taken", "taken", "jump", "taken"]
    restarted = [clock.judge(k / 60, 0.0) for k in range(62)]
    assert restarted[:60] == ["stale"] * 60
    assert restarted[60:] == ["retimed", "taken"]


def test_after_a_network_outage_the_flight_clock_has_run_on():
    """Five seconds without a state: the next one, five seconds later in flight time, is
    taken; one further ahead than the outage explains is a jump."""
    clock = StateClock(max_step=1.0)
    assert clock.judge(10.0, now=100.0) == "taken"
    assert clock.judge(15.0, now=105.0) == "taken"
    assert clock.judge(30.0, now=105.1) == "jump"
