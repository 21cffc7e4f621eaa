"""Hardware-in-the-loop: the bridge, the mock controller and the publisher as separate
processes over real UDP and Zenoh on loopback, with faults injected."""

import os
import socket
import time
from pathlib import Path

import pytest

from pipeline.chain.synthetic_publisher import start_synthetic
from robot.errors import LinkProcessError
from robot.link.launcher import LaunchSettings, LinkProcesses
from robot.link.ports import free_port
from robot.link.udp_impairment import Impairment
from tests.soak import soak_seconds

pytestmark = pytest.mark.hil
SOAK_SECONDS = soak_seconds(10.0)


def _shm():
    """Shared-memory segments, but Python's own (``psm_*``: the 3-D view's ring, which tests
    on other workers make and remove meanwhile; the link's processes use none)."""
    if not Path("/dev/shm").is_dir():
        return set()
    return {p for p in os.listdir("/dev/shm") if not p.startswith("psm_")}


def _mapped_by_a_live_process() -> set[str]:
    """Shared-memory segments some running process has mapped (other test workers' Zenoh
    sessions make and hold their own while this test runs: not left behind by it)."""
    names = set()
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            maps = Path(f"/proc/{pid}/maps").read_text()
        except OSError:
            continue
        names.update(line.rsplit("/dev/shm/", 1)[1].split(" ")[0]
                     for line in maps.splitlines() if "/dev/shm/" in line)
    return names


@pytest.fixture()
def no_leftovers():
    before = _shm()
    yield
    left = _shm() - before - _mapped_by_a_live_process()
    assert left == set(), "shared-memory segments left behind"


def _no_fault(cell):
    return cell.controller_status is not None and cell.controller_status.faults == 0


def test_following_a_stream(tmp_path, no_leftovers):
    """SOAK_SECONDS of following (10 s bounded, ROBOCUE_SOAK_SECONDS longer)."""
    with LinkProcesses(tmp_path) as cell:
        start_synthetic(cell)
        time.sleep(SOAK_SECONDS)
        cell.wait_for(lambda c: c.controller_status.cycles > 200 * SOAK_SECONDS, 5,
                      "controller status")
        bridge, controller = cell.bridge_status, cell.controller_status
    assert controller.faults == 0 and controller.motors_on, controller
    # A host stall longer than the 50 ms lead stops the robot and joins the stream again:
    # safe, and counted, but not the point here.
    # The publisher's 60 Hz, less about three seconds of starting.
    assert bridge.state in ("following", "resuming"), bridge
    assert bridge.commands > 60 * (SOAK_SECONDS - 3), bridge
    # A cycle without a reply needs the host to stall a whole cycle (tools/soak_egm.py
    # measures how often: about 0.1 % here, more on a shared host: 5.2 % once under another
    # tenant's load); a bridge that fails to answer would miss them all.
    assert controller.missed_replies <= 0.2 * controller.cycles, controller
    assert bridge.dropped_malformed == 0 and bridge.dropped_foreign == 0


def test_five_percent_packet_loss_gives_no_fault(tmp_path, no_leftovers):
    settings = LaunchSettings(impairment=Impairment(loss=0.05, duplicate=0.01, reorder=0.01,
                                                 jitter=0.0005, seed=11))
    with LinkProcesses(tmp_path, settings) as cell:
        start_synthetic(cell)
        time.sleep(10)
        cell.wait_for(lambda c: c.controller_status.cycles > 2000, 5, "controller status")
        controller = cell.controller_status
    assert controller.faults == 0 and controller.motors_on, controller
    assert controller.missed_replies > 0.05 * controller.cycles  # the loss was real


def test_publisher_killed_then_back(tmp_path, no_leftovers):
    with LinkProcesses(tmp_path) as cell:
        start_synthetic(cell)
        cell.wait_for(lambda c: c.bridge_status.state == "following", 10, "following")
        time.sleep(3)
        cell.kill_publisher()
        # How long the stop takes is the player's (test_reference_player checks it in
        # controller cycles); here: it comes, and without a fault.
        cell.wait_for(lambda c: c.bridge_status.state == "holding", 10, "the robot at rest")
        assert cell.controller_status.faults == 0
        start_synthetic(cell)
        cell.wait_for(lambda c: c.bridge_status.state in ("resuming", "following"), 5, "moving again")
        time.sleep(2)
        cell.wait_for(_no_fault, 2, "no fault")
        # At least the stop for the kill (a new publisher's first frames may come unevenly
        # and cost another, as safely).
        assert cell.bridge_status.watchdog_stops + cell.bridge_status.underruns >= 1
        assert cell.bridge_status.limit_stops == 0


def test_controller_restarted(tmp_path, no_leftovers):
    with LinkProcesses(tmp_path) as cell:
        start_synthetic(cell)
        cell.wait_for(lambda c: c.bridge_status.state == "following", 10, "following")
        cell.restart_controller()
        cell.wait_for(lambda c: c.controller_status.cycles > 500, 10, "the new controller")
        cell.wait_for(lambda c: c.bridge_status.state in ("resuming", "following"), 5, "moving")
        assert cell.controller_status.faults == 0, cell.controller_status
        # Back within the controller's timeout its numbering starts again and the references
        # go on; after it, a new session from its feedback: either way, said.
        assert any("restarted" in e or "numbering again" in e for e in cell.bridge_status.events)


def test_mock_controller_driven_like_a_teach_pendant(tmp_path, no_leftovers):
    with LinkProcesses(tmp_path) as cell:
        cell.wait_for(lambda c: c.controller_status.cycles > 50, 10, "controller")
        cell.control("rapid_stop")
        cell.wait_for(lambda c: c.controller_status.mci_state == "stopped", 3, "EGM stopped")
        cycles = cell.controller_status.cycles
        time.sleep(0.5)
        assert cell.controller_status.cycles == cycles  # streams nothing while stopped
        cell.control("rapid_start")
        cell.wait_for(lambda c: c.controller_status.mci_state == "running"
                      and c.controller_status.sessions == 2, 3, "EGM running again")
        cell.control("motors_off")
        cell.wait_for(lambda c: not c.controller_status.motors_on, 3, "motors off")


def test_track_on_a_channel_of_its_own(tmp_path, no_leftovers):
    with LinkProcesses(tmp_path, LaunchSettings(track="own")) as cell:
        start_synthetic(cell)
        cell.wait_for(lambda c: c.bridge_status.state == "following", 10, "following")
        time.sleep(3)
        controller, bridge = cell.controller_status, cell.bridge_status
    assert controller.faults == 0 and controller.motors_on, controller
    # Both channels answered: a cycle counts as replied only when every channel was (a
    # bridge deaf to one channel would reply to none; a host stall of a few hundred ms in
    # this short window costs a sixth of them).
    assert controller.replies > 0.5 * controller.cycles, controller
    assert bridge.controller_messages > 1.9 * controller.cycles * 0.5, bridge


def test_the_launched_link_is_the_link_file_with_loopback_ports(tmp_path):
    """The processes start from the link file given (the shipped one by default): its values
    reach the configuration they are given, with the cell named, every address on loopback,
    free ports, EGM from the mock controller's port only, and the Zenoh file the run writes
    for the bridge's role: the user's (here an empty one) with the run's own credentials and
    access control."""
    import tomllib

    from robot.link.config import DEFAULT_LINK, load_link

    shipped = load_link(DEFAULT_LINK)
    (tmp_path / "a").mkdir()
    processes = LinkProcesses(tmp_path / "a")  # not started: the configuration only
    processes.close()
    launched = processes.config
    assert launched.bridge == shipped.bridge and launched.mock == shipped.mock
    assert launched.egm.track == shipped.egm.track and launched.egm.cycle == shipped.egm.cycle

    data = tomllib.loads(DEFAULT_LINK.read_text())
    data["bridge"]["lead_s"], data["mock"]["position_gain"] = 0.07, 7.5
    data["egm"].update(controller_address="10.0.0.9", controller_port=6515, track="own")
    (tmp_path / "zenoh.json5").write_text("{}")
    data["zenoh"]["config"] = "zenoh.json5"
    import tomli_w

    edited = tmp_path / "edited.toml"
    edited.write_text(tomli_w.dumps(data))
    (tmp_path / "b").mkdir()
    processes = LinkProcesses(tmp_path / "b", LaunchSettings(link=edited, watchdog=0.3))
    processes.close()
    config = processes.config
    assert config.bridge.lead == 0.07 and config.mock.position_gain == 7.5
    assert config.bridge.watchdog == 0.3  # a launch setting in place of the file's
    assert config.egm.track == "own"
    assert config.egm.controller_address == config.egm.bridge_address == "127.0.0.1"
    assert config.egm.controller_port > 0 and config.egm.bridge_port != shipped.egm.bridge_port
    assert config.cell.startswith("hil") and config.cell != shipped.cell
    assert config.zenoh.listen[0].startswith("tcp/127.0.0.1:")
    assert config.zenoh.config.parent == processes.credentials.directory
    assert not config.zenoh.insecure


def test_the_cell_file_given_is_the_one_the_bridge_guards_and_the_mock_plays(tmp_path,
                                                                             monkeypatch):
    """A cell whose track is usable from 0.6 m and stands at 0.7 m: the mock controller's
    robot starts there, and the bridge refuses a command the shipped cell would allow (the
    track at 0.55 m, outside this cell's working range): they hold the robot to the cell
    the chain plans for (named relative to where the run starts, not where they do)."""
    import numpy as np

    from robot.cell import DEFAULT_CELL, load_cell
    from robot.joint_command import JointCommand
    from robot.link.command_publisher import JointCommandPublisher
    from robot.link.messages import JointState, decode

    text = DEFAULT_CELL.read_text()
    text = text.replace("usable_range_mm = [0, 1000]", "usable_range_mm = [600, 1000]")
    text = text.replace("neutral_mm = 500 ", "neutral_mm = 700 ")
    (tmp_path / "narrow-cell.toml").write_text(text)
    monkeypatch.chdir(tmp_path)
    path = Path("narrow-cell.toml")  # relative, as a user types it: the processes start elsewhere
    cell = load_cell(path)
    assert cell.neutral[0] == 0.7 and cell.lower[0] == 0.6
    states = []
    with LinkProcesses(tmp_path / "run", LaunchSettings(cell=path)) as link:
        link.watch(link.keys.joint_state, lambda s: states.append(s.payload.to_bytes()))
        link.wait_for(lambda c: c.controller_status.replies > 50 and states, 10, "served")
        assert abs(decode(JointState, states[-1]).positions[0] - 0.7) < 1e-9
        publisher = JointCommandPublisher(link.open_session("motion"), link.keys, "test")
        position = cell.neutral.copy()
        position[0] = 0.55
        zeros = np.zeros((1, 7))
        publisher.put(JointCommand(0.0, 0.004, position[None, :], zeros, zeros))
        link.wait_for(lambda c: c.bridge_status.commands_refused > 0, 10, "the refusal")
        assert any("track): setpoint outside the working limits" in e
                   for e in link.bridge_status.events)
        assert link.controller_status.faults == 0


def test_a_bridge_that_cannot_listen_fails_the_start_with_its_own_reason(tmp_path, no_leftovers):
    """The Zenoh port taken by someone else between its choice and the bridge's bind: the
    start fails naming the bridge (its error line, not a later "cannot connect"), and leaves
    no process behind."""
    cell = LinkProcesses(tmp_path)
    squatter = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    squatter.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    squatter.bind(("127.0.0.1", cell._ports[0]))
    squatter.listen()
    try:
        began = time.monotonic()
        with pytest.raises(LinkProcessError, match="bridge did not start.*already in use"):
            cell.start()
        assert time.monotonic() - began < 15.0  # its own error, not the 20 s wait running out
    finally:
        squatter.close()
    assert cell.bridge.popen.poll() is not None


def test_free_ports_are_below_the_ephemeral_range():
    """Outgoing connections take ports from the ephemeral range: a listener's port chosen
    there can be taken before the listener binds it."""
    span = Path("/proc/sys/net/ipv4/ip_local_port_range")
    low = int(span.read_text().split()[0]) if span.exists() else 0
    if low <= 11000:
        pytest.skip("no room below this system's ephemeral range")
    ports = {free_port() for _ in range(20)} | {free_port(socket.SOCK_DGRAM) for _ in range(20)}
    assert all(port < low for port in ports) and len(ports) > 30
