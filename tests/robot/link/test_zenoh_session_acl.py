"""Access control from a Zenoh configuration file keeps a publisher out of a denied key."""

import os
import time

from robot.link.config import load_link
from robot.link.launcher import link_toml
from robot.link.ports import free_port
from robot.link.zenoh_session import Keys, open_session

ACL = """{
  mode: "peer",
  scouting: { multicast: { enabled: false } },
  transport: { shared_memory: { enabled: false } },
  access_control: {
    enabled: true,
    default_permission: "allow",
    rules: [{ id: "no-joint-commands", permission: "deny", flows: ["ingress", "egress"],
              messages: ["put"], key_exprs: ["KEY"] }],
    subjects: [{ id: "loopback", interfaces: ["lo"] }],
    policies: [{ rules: ["no-joint-commands"], subjects: ["loopback"] }],
  },
}
"""


def test_a_denied_key_keeps_its_publisher_out(tmp_path):
    port = free_port()
    path = tmp_path / "link.toml"
    path.write_text(link_toml(f"acl{os.getpid()}", port, free_port(), free_port(), "same", 0.004, 0.1))
    open_config = load_link(path)
    keys = Keys.of(open_config)
    (tmp_path / "acl.json5").write_text(ACL.replace("KEY", keys.joint_command))
    guarded_path = tmp_path / "guarded.toml"
    guarded_path.write_text(path.read_text().replace('config = ""', 'config = "acl.json5"'))
    guarded = load_link(guarded_path)
    received = {"command": 0, "status": 0}
    listener = open_session(guarded, listen=True)  # the bridge's side, with the ACL
    subscribers = [
        listener.declare_subscriber(keys.joint_command, lambda s: received.__setitem__(
            "command", received["command"] + 1)),
        listener.declare_subscriber(keys.bridge_status, lambda s: received.__setitem__(
            "status", received["status"] + 1)),
    ]
    talker = open_session(open_config)
    try:
        time.sleep(0.5)
        command = talker.declare_publisher(keys.joint_command)
        status = talker.declare_publisher(keys.bridge_status)
        time.sleep(0.3)
        for _ in range(20):
            command.put(b"x")
            status.put(b"y")
            time.sleep(0.01)
        time.sleep(0.5)
        command.undeclare()
        status.undeclare()
    finally:
        for subscriber in subscribers:
            subscriber.undeclare()
        talker.close()
        listener.close()
    assert received["status"] == 20  # the link works ...
    assert received["command"] == 0  # ... but not for the denied key
