"""Zenoh sessions: the safe defaults hold unless a Zenoh file sets the key itself, and two
connecting processes reach each other through the listening one."""

import json
import os
import socket
import time

import pytest

from robot.errors import LinkConfigError
from robot.link.config import load_link
from robot.link.launcher import link_toml
from robot.link.ports import free_port
from robot.link.zenoh_session import Keys, close_session, open_session, session_config


def _link(tmp_path, zenoh_file: str | None = None):
    path = tmp_path / "link.toml"
    text = link_toml(f"zs{os.getpid()}", free_port(), free_port(socket.SOCK_DGRAM),
                     free_port(socket.SOCK_DGRAM), "same", 0.004, 0.1)
    if zenoh_file is not None:
        (tmp_path / "zenoh.json5").write_text(zenoh_file)
        text = text.replace('config = ""', 'config = "zenoh.json5"')
    path.write_text(text)
    return load_link(path)


def _settings(config, listen: bool) -> dict:
    z = session_config(config, listen)
    return {key: json.loads(z.get_json(key)) for key in (
        "mode", "scouting/multicast/enabled", "transport/shared_memory/enabled",
        "listen/endpoints", "connect/endpoints")}


@pytest.mark.parametrize("zenoh_file", [None, "{}", "// nothing but a comment\n{ metadata: {} }"])
def test_the_safe_defaults_hold_without_a_file_and_with_an_empty_one(tmp_path, zenoh_file):
    """Listening: a peer on the link's endpoints; connecting: a client with no listener."""
    config = _link(tmp_path, zenoh_file)
    listening, connecting = _settings(config, listen=True), _settings(config, listen=False)
    for settings in (listening, connecting):
        assert settings["scouting/multicast/enabled"] is False
        assert settings["transport/shared_memory/enabled"] is False
    assert listening["mode"] == "peer"
    assert listening["listen/endpoints"] == list(config.zenoh.listen)
    assert connecting["mode"] == "client"
    assert connecting["listen/endpoints"] == []
    assert connecting["connect/endpoints"] == list(config.zenoh.connect)


def test_a_key_the_file_sets_itself_is_kept(tmp_path):
    config = _link(tmp_path, """{
      mode: "peer",
      scouting: { multicast: { enabled: true } },
      transport: { shared_memory: { enabled: true } },
      listen: { endpoints: ["tcp/127.0.0.1:0"] },
    }""")
    for listen in (True, False):
        settings = _settings(config, listen)
        assert settings["mode"] == "peer"
        assert settings["scouting/multicast/enabled"] is True
        assert settings["transport/shared_memory/enabled"] is True
    assert _settings(config, listen=False)["listen/endpoints"] == ["tcp/127.0.0.1:0"]


def test_a_file_that_does_not_parse_is_a_one_line_error(tmp_path):
    config = _link(tmp_path, "{ mode: ")
    with pytest.raises(LinkConfigError, match="zenoh.json5: invalid Zenoh configuration") as info:
        session_config(config, listen=False)
    assert "\n" not in str(info.value)


def test_connecting_processes_reach_each_other_through_the_listening_one(tmp_path):
    config = _link(tmp_path)
    key = Keys.of(config).aircraft_state
    received = []
    listener = open_session(config, listen=True)
    publishing = subscribing = None
    entities = []
    try:
        publishing, subscribing = open_session(config), open_session(config)
        entities.append(subscribing.declare_subscriber(key, lambda s: received.append(1)))
        publisher = publishing.declare_publisher(key)
        entities.append(publisher)
        deadline = time.monotonic() + 10.0
        while not received and time.monotonic() < deadline:
            publisher.put(b"x")
            time.sleep(0.05)
    finally:
        for entity in entities:
            entity.undeclare()
        for session in (publishing, subscribing):
            close_session(session, ())
        listener.close()
    assert received
