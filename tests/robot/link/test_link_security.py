"""Who may move the robot: the launched link's per-run credentials and access control, a
user's own Zenoh file passed through, a standalone process refusing a link without
authentication, one command source at a time, and the bridge's stop before it exits."""

import json
import os
import socket
import stat
import subprocess
import sys
import time

import numpy as np
import pytest
import zenoh

from pipeline.chain.synthetic_publisher import start_synthetic
from robot.cell import load_cell
from robot.joint_command import JointCommand
from robot.link.command_publisher import JointCommandPublisher
from robot.link.egm import robot_bytes
from robot.link.launcher import ROOT, LaunchSettings, LinkProcesses, link_toml
from robot.link.ports import free_port

pytestmark = pytest.mark.hil


def _client(port: int, user: str | None = None, password: str | None = None) -> zenoh.Session:
    """A Zenoh client on loopback port ``port``, with the credentials given (none if None)."""
    config = zenoh.Config()
    config.insert_json5("mode", '"client"')
    config.insert_json5("scouting/multicast/enabled", "false")
    config.insert_json5("listen/endpoints", "[]")
    config.insert_json5("connect/endpoints", json.dumps([f"tcp/127.0.0.1:{port}"]))
    if user is not None:
        config.insert_json5("transport/auth/usrpwd",
                            json.dumps({"user": user, "password": password}))
    return zenoh.open(config)


def _zenoh_port(link: LinkProcesses) -> int:
    return int(link.config.zenoh.listen[0].rsplit(":", 1)[1])


def _command(cell, t: float, offset: float = 0.0) -> JointCommand:
    """One setpoint at rest, joint 1 ``offset`` rad from neutral (seven SI axes)."""
    position = cell.neutral.copy()
    position[1] += offset
    zeros = np.zeros((1, 7))
    return JointCommand(t, 0.004, position[None, :], zeros, zeros)


def test_a_process_without_the_runs_credentials_cannot_connect_nor_move_the_robot(
        tmp_path):
    """On a launched link, a client with no credentials, or a wrong password, is refused at
    connection; a client holding another role's credentials (the flight's) cannot put joint
    commands nor read every key; the chain's own role can."""
    cell = load_cell()
    with LinkProcesses(tmp_path) as link:
        port = _zenoh_port(link)
        for user, password in ((None, None), ("motion", "not-the-password")):
            with pytest.raises(zenoh.ZError):
                _client(port, user, password).close()
        flight = link.open_session("flight")
        seen: list[str] = []
        spy = link.open_session("flight").declare_subscriber(
            f"{link.keys.root}/**", lambda s: seen.append(str(s.key_expr)))
        intruder = JointCommandPublisher(flight, link.keys, "intruder")
        for k in range(20):
            intruder.put(_command(cell, k * 0.004, 0.3))
            time.sleep(0.01)
        time.sleep(0.5)
        assert link.bridge_status.commands == 0, link.bridge_status
        assert seen == []
        spy.undeclare()
        chain = JointCommandPublisher(link.open_session("motion"), link.keys, "chain")
        chain.put(_command(cell, 0.0))
        link.wait_for(lambda c: c.bridge_status.commands == 1, 5, "the chain's command")


def test_the_runs_credentials_are_private(tmp_path):
    """The credentials directory is the user's alone (0700), every file in it 0600."""
    link = LinkProcesses(tmp_path)
    try:
        directory = link.credentials.directory
        assert stat.S_IMODE(directory.stat().st_mode) == 0o700
        files = list(directory.iterdir())
        assert len(files) >= 7
        assert all(stat.S_IMODE(f.stat().st_mode) == 0o600 for f in files)
    finally:
        link.close()


def test_a_users_zenoh_file_reaches_the_launched_processes(tmp_path):
    """A link file naming a Zenoh file with user/password: the launched bridge checks that
    file's users (its credentials connect, none do not), as ``robocue bridge`` would."""
    (tmp_path / "users.txt").write_text("site:site-secret\n")
    (tmp_path / "site.json5").write_text(json.dumps({"transport": {"auth": {"usrpwd": {
        "user": "site", "password": "site-secret",
        "dictionary_file": str(tmp_path / "users.txt")}}}}))
    (tmp_path / "site.toml").write_text('[zenoh]\nconfig = "site.json5"\n')
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    with LinkProcesses(run_dir, LaunchSettings(link=tmp_path / "site.toml")) as link:
        port = _zenoh_port(link)
        with pytest.raises(zenoh.ZError):
            _client(port).close()
        _client(port, "site", "site-secret").close()
        link.wait_for(lambda c: c.controller_status is not None, 10, "the controller")


def _robocue(args: list[str], timeout: float = 30.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pipeline.cli", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout)


def test_a_standalone_process_refuses_a_link_without_authentication(tmp_path):
    """``robocue bridge`` on the shipped link (no Zenoh file): one line, exit 2, nothing
    served."""
    path = tmp_path / "link.toml"
    path.write_text(link_toml("sec", free_port(), free_port(), free_port(),
                              zenoh_config=None).replace("insecure = true", "insecure = false"))
    result = _robocue(["bridge", "--link", str(path)])
    assert result.returncode == 2, result
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "no authentication" in lines[0] and "insecure" in lines[0]


def test_mutual_tls_counts_only_on_tls_endpoints(tmp_path):
    """A Zenoh file asking for mutual TLS while the link listens on tcp/ authenticates
    nobody: refused like a link without authentication."""
    (tmp_path / "mtls.json5").write_text(json.dumps(
        {"transport": {"link": {"tls": {"enable_mtls": True}}}}))
    path = tmp_path / "link.toml"
    path.write_text(link_toml("sec", free_port(), free_port(), free_port(),
                              zenoh_config=tmp_path / "mtls.json5"))
    result = _robocue(["bridge", "--link", str(path)])
    assert result.returncode == 2 and "no authentication" in result.stderr, result


def test_an_insecure_link_is_an_explicit_choice_that_is_warned_about(tmp_path):
    path = tmp_path / "link.toml"
    path.write_text(link_toml("sec", free_port(), free_port(), free_port()))
    process = subprocess.Popen([sys.executable, "-m", "pipeline.cli", "bridge", "--link",
                                str(path)], cwd=ROOT, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    try:
        assert "serving EGM" in process.stdout.readline()
    finally:
        process.terminate()
        _, err = process.communicate(timeout=20)
    assert "warning" in err and "no authentication" in err


def test_a_second_command_source_is_refused_until_the_first_falls_silent(tmp_path):
    """Two publishers with the chain's role: the second's commands are refused and counted
    while the first streams; once the first has been silent beyond the watchdog, the second
    takes over, as a hand-over. The watchdog is 1 s here: a host too busy to send the first's
    next command within it would hand over early, and that is not what is tested."""
    cell = load_cell()
    with LinkProcesses(tmp_path, LaunchSettings(watchdog=1.0)) as link:
        session = link.open_session("motion")
        first = JointCommandPublisher(session, link.keys, "first")
        second = JointCommandPublisher(session, link.keys, "second")
        for k in range(30):
            first.put(_command(cell, k * 0.004))
            second.put(_command(cell, k * 0.004, 0.2))
            time.sleep(0.004)
        link.wait_for(lambda c: c.bridge_status.commands_foreign == 30, 5, "second refused")
        assert link.bridge_status.commands == 30
        assert link.bridge_status.source == first.source
        assert any("second source" in e for e in link.bridge_status.events)
        time.sleep(link.config.bridge.watchdog + 0.2)
        second.put(_command(cell, 1.0))
        link.wait_for(lambda c: c.bridge_status.source == second.source, 5, "the hand-over")
        assert link.bridge_status.commands_foreign == 30


def test_the_bridge_brings_the_robot_to_rest_before_it_exits(tmp_path):
    """SIGTERM to the bridge while the robot follows a stream: its last status (the JSON line
    it prints on exit) says the robot was at rest, and the controller saw no fault."""
    with LinkProcesses(tmp_path) as link:
        start_synthetic(link)
        link.wait_for(lambda c: c.bridge_status.state == "following", 10, "following")
        time.sleep(1.0)
        link.bridge.popen.terminate()
        link.bridge.popen.wait(timeout=15)
        link.bridge._reader.join(timeout=5)
        last = json.loads(link.bridge.lines[-1])
        assert link.bridge.popen.returncode == 0
        assert last["state"] == "holding", last
        assert any("the bridge is stopping" in e for e in last["events"])
        assert link.controller_status.faults == 0
        assert os.path.exists(link.directory)
        # The controller stops as cleanly on its SIGTERM: its counters, exit 0.
        assert link.controller.stop() == 0
        counters = json.loads(link.controller.lines[-1])
        assert int(counters.get("faults", 0)) == 0 and int(counters["cycles"]) > 0


def test_egm_from_any_port_but_the_controllers_is_never_served(tmp_path):
    """The launched bridge takes EGM from the mock controller's port only: while the
    controller is gone (killed, 1.5 s), another local port sending well-formed EgmRobot
    messages gets no reply and is counted foreign; the controller, back on its port, is
    served from where it left the robot."""
    cell = load_cell()
    with LinkProcesses(tmp_path) as link, socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as intruder:
        link.wait_for(lambda c: c.controller_status.replies > 50, 10, "the controller served")
        link.controller.kill()
        intruder.bind(("127.0.0.1", 0))
        intruder.settimeout(0.01)
        fake = cell.neutral.copy()
        fake[1] += 0.5
        target = (link.config.egm.bridge_address, link.config.egm.bridge_port)
        replies = 0
        for n in range(1, 151):
            intruder.sendto(robot_bytes(n, n * 4, fake, fake, True, "running", "running",
                                        n * 0.004), target)
            try:
                intruder.recv(65535)
                replies += 1
            except TimeoutError:
                pass
        link.start_controller(list(cell.neutral))
        link.controller_status = None
        link.wait_for(lambda c: c.controller_status.replies > 50, 10, "the controller again")
        assert replies == 0
        assert link.bridge_status.dropped_foreign >= 150
        assert link.controller_status.faults == 0
