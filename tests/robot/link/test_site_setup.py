"""robocue link-setup: a secure link for several hosts, written from their description, and
flown on loopback as three hosts (three folders, three groups of processes)."""

import json
import socket
import stat
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import zenoh

from aircraft.recording import read_run
from aircraft.sample import AircraftSample, FlightPhase
from robot.cell import load_cell
from robot.joint_command import JointCommand
from robot.link.command_publisher import JointCommandPublisher
from robot.link.config import load_link
from robot.link.launcher import ROOT
from robot.link.messages import BridgeStatus, Stamper, decode, encode_aircraft_state
from robot.link.ports import free_port
from robot.link.site_setup import load_site, write_site
from robot.link.zenoh_session import Keys, open_session

SITE = """
[site]
name = "loop"
port = {port}
cell = "site{pid}"

[controller]
address = "127.0.0.1"
egm_port = {egm}

[[host]]
name = "cell-pc"
address = "127.0.0.1"
roles = ["bridge", "controller", "supervisor"]

[[host]]
name = "motion-pc"
address = "127.0.0.1"
roles = ["motion"]

[[host]]
name = "sim-pc"
address = "127.0.0.1"
roles = ["flight"]
"""


def _site(tmp_path: Path) -> Path:
    path = tmp_path / "site.toml"
    path.write_text(SITE.format(port=free_port(), egm=free_port(socket.SOCK_DGRAM),
                                pid=id(tmp_path) % 100000))
    return path


def _robocue(args, **kwargs):
    return subprocess.run([sys.executable, "-m", "pipeline.cli", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=120, **kwargs)


def test_the_set_up_has_a_folder_per_host_with_private_keys_and_role_rules(tmp_path):
    site = load_site(_site(tmp_path))
    folders = write_site(site, tmp_path / "out")
    assert [f.name for f in folders] == ["cell-pc", "motion-pc", "sim-pc"]
    keys = sorted((tmp_path / "out").rglob("*-key.pem"))
    assert len(keys) == 1 + 5  # the authority's, one per role on each host
    assert all(stat.S_IMODE(k.stat().st_mode) == 0o600 for k in keys)
    bridge = json.loads((tmp_path / "out/cell-pc/zenoh-bridge.json5").read_text())
    acl = bridge["access_control"]
    assert acl["default_permission"] == "deny"
    subjects = {s["id"]: s["cert_common_names"] for s in acl["subjects"]}
    assert subjects == {"controller": ["controller.cell-pc"], "motion": ["motion.motion-pc"],
                        "flight": ["flight.sim-pc"], "supervisor": ["supervisor.cell-pc"]}
    for folder, role in (("cell-pc", "bridge"), ("motion-pc", "motion"), ("sim-pc", "flight")):
        config = load_link(tmp_path / "out" / folder / f"link-{role}.toml")
        assert config.zenoh.connect[0].startswith("tls/127.0.0.1:")
        assert not config.zenoh.insecure


@pytest.mark.parametrize("text, words", [
    ("[site]\nname = 'x'\n[controller]\naddress = '10.0.0.1'\n", "no [[host]]"),
    ("[site]\nname = 'x'\n[controller]\naddress = '10.0.0.1'\n[[host]]\nname = 'a'\n"
     "address = '10.0.0.2'\nroles = ['motion']\n", "role 'bridge'"),
    ("[site]\nname = 'x'\n[controller]\naddress = 'nowhere'\n", "not an IP address"),
    ("[site]\nname = 'x'\n[controller]\naddress = '10.0.0.1'\n[[host]]\nname = 'a'\n"
     "address = '10.0.0.2'\nroles = ['bridge', 'root']\n", "distinct roles"),
])
def test_a_bad_description_is_one_line_and_exit_2(tmp_path, text, words):
    path = tmp_path / "site.toml"
    path.write_text(text)
    result = _robocue(["link-setup", str(path), "--out", str(tmp_path / "out")])
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and words in lines[0], result.stderr
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def _level(t: float) -> AircraftSample:
    """Level flight at time t [s]."""
    return AircraftSample(t=t, fx=0.0, fy=0.0, fz=-9.81, p=0.0, q=0.0, r=0.0, pdot=0.0,
                          qdot=0.0, rdot=0.0, phi=0.0, theta=0.0, psi=1.4, lat=0.77, lon=0.45,
                          alt_msl=400.0, alt_agl=300.0, climb_rate=0.0, airspeed=50.0,
                          groundspeed=50.0, mach=0.15, nz=1.0, wow=False,
                          phase=FlightPhase.CRUISE)


def _tls_client(port: int, folder: Path | None, role: str | None) -> zenoh.Session:
    """A client of the site's listener with ``role``'s certificate in ``folder`` (none if
    None): how an intruder would try."""
    config = zenoh.Config()
    config.insert_json5("mode", '"client"')
    config.insert_json5("scouting/multicast/enabled", "false")
    config.insert_json5("listen/endpoints", "[]")
    config.insert_json5("connect/endpoints", json.dumps([f"tls/127.0.0.1:{port}"]))
    tls = {"root_ca_certificate": str(folder / "ca.pem") if folder else "", "enable_mtls": True}
    if role is not None:
        tls.update(connect_certificate=str(folder / f"{role}.pem"),
                   connect_private_key=str(folder / f"{role}-key.pem"))
    if not folder:
        tls.pop("root_ca_certificate")
    config.insert_json5("transport/link/tls", json.dumps(tls))
    return zenoh.open(config)


@pytest.mark.hil
@pytest.mark.jsbsim
def test_three_hosts_on_loopback_fly_and_keep_intruders_out(tmp_path):
    """The set-up for three hosts, each folder used by its own processes: the bridge and the
    mock controller (cell-pc), the motion chain (motion-pc), the flight (sim-pc) fly a
    scenario, the bridge takes the chain's commands; before it, a client without a
    certificate cannot connect, and one with the flight's certificate cannot put joint
    commands."""
    out = tmp_path / "out"
    assert _robocue(["link-setup", str(_site(tmp_path)), "--out", str(out)]).returncode == 0
    cell_pc, motion_pc, sim_pc = out / "cell-pc", out / "motion-pc", out / "sim-pc"
    bridge_config = load_link(cell_pc / "link-bridge.toml")
    port = int(bridge_config.zenoh.listen[0].rsplit(":", 1)[1])
    keys = Keys.of(bridge_config)
    statuses: list[BridgeStatus] = []
    processes = []

    def start(folder: Path, args: list[str]) -> subprocess.Popen:
        process = subprocess.Popen([sys.executable, "-m", "pipeline.cli", *args], cwd=folder,
                                   stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        processes.append(process)
        assert process.stdout.readline(), args  # serving
        return process

    supervisor = None
    try:
        bridge = start(cell_pc, ["bridge", "--link", "link-bridge.toml"])
        start(cell_pc, ["mock-robot", "--link", "link-controller.toml"])
        supervisor = open_session(load_link(cell_pc / "link-supervisor.toml"))
        watching = supervisor.declare_subscriber(
            keys.bridge_status, lambda s: statuses.append(decode(BridgeStatus, s.payload.to_bytes())))
        deadline = time.monotonic() + 20
        while not statuses and time.monotonic() < deadline:
            time.sleep(0.05)
        assert statuses, "no bridge status through the site's TLS link"

        with pytest.raises(zenoh.ZError):
            _tls_client(port, None, None).close()
        with pytest.raises(zenoh.ZError):
            _tls_client(port, sim_pc, None).close()  # the site's authority, no certificate
        flight = _tls_client(port, sim_pc, "flight")
        cell = load_cell()
        intruder = JointCommandPublisher(flight, keys, "intruder")
        zeros = np.zeros((1, 7))
        for k in range(20):
            position = cell.neutral.copy()
            position[1] += 0.3
            intruder.put(JointCommand(k * 0.004, 0.004, position[None, :], zeros, zeros))
            time.sleep(0.01)
        time.sleep(0.5)
        assert statuses[-1].commands == 0
        intruder.undeclare()
        flight.close()

        motion = start(motion_pc, ["motion", "--link", "link-motion.toml"])
        time.sleep(1.0)
        # Aircraft states from a role that does not own them (the supervisor's certificate):
        # the motion chain never sees them.
        foreign = supervisor.declare_publisher(keys.aircraft_state)
        stamper = Stamper()
        for k in range(30):
            foreign.put(encode_aircraft_state(_level(k / 60), stamper))
            time.sleep(0.005)
        foreign.undeclare()
        flown = subprocess.run([sys.executable, "-m", "pipeline.cli", "fly", "takeoff-rotation",
                                "--publish", "--link", "link-flight.toml", "--realtime",
                                "--duration", "3", "--out", str(tmp_path / "sim.db")],
                               cwd=sim_pc, capture_output=True, text=True, timeout=120)
        assert flown.returncode == 0, flown.stdout + flown.stderr
        deadline = time.monotonic() + 20
        while statuses[-1].commands < 150 and time.monotonic() < deadline:
            time.sleep(0.1)
        last = statuses[-1]
        assert last.commands >= 150, last  # 3 s at 60 Hz, after the warm-up
        assert last.commands_refused == 0 and last.commands_foreign == 0
        watching.undeclare()
    finally:
        if supervisor is not None:
            supervisor.close()
        outputs = {}
        for process in reversed(processes):
            process.terminate()
            try:
                outputs[process.pid] = process.communicate(timeout=20)[0]
            except subprocess.TimeoutExpired:
                process.kill()
                outputs[process.pid] = process.communicate()[0]
    assert bridge.returncode == 0
    _, samples = read_run(tmp_path / "sim.db")
    counts = json.loads(outputs[motion.pid].strip().splitlines()[-1])
    assert counts["frames"] == len(samples), counts  # the flight's states, and none other
