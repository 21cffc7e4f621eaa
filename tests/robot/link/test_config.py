"""The link configuration: the shipped one loads; a malformed one names the key."""

import pytest

from robot.errors import LinkConfigError
from robot.link.config import DEFAULT_LINK, load_link
from robot.link.messages import MessageError, Stamper, decode, decode_joint_command, encode_joint_command
from robot.proto import link_pb2


def test_the_shipped_configuration_loads():
    config = load_link()
    assert config.egm.cycle == 0.004 and config.bridge.watchdog == 0.1
    assert config.zenoh.listen and config.zenoh.connect


@pytest.mark.parametrize("old, new, key", [
    ('track = "same"', 'track = "sideways"', "egm.track"),
    ("watchdog_s = 0.1", "watchdog_s = -1", "bridge.watchdog_s"),
    ('controller_address = "127.0.0.1"', 'controller_address = "robot"', "egm.controller_address"),
    ('cell = "irb7600"', 'cell = "irb 7600"', "link.cell"),
    ("lead_s = 0.05", "lead_s = 0.05\nspeling = 1", "bridge.speling"),
    ('config = ""', 'config = "missing.json5"', "zenoh.config"),
])
def test_a_malformed_configuration_names_the_key(tmp_path, old, new, key):
    text = DEFAULT_LINK.read_text()
    assert old in text
    path = tmp_path / "link.toml"
    path.write_text(text.replace(old, new, 1))
    with pytest.raises(LinkConfigError, match=key.replace(".", r"\.")) as info:
        load_link(path)
    assert "\n" not in str(info.value)


def test_a_link_file_sets_what_it_says_and_the_shipped_file_the_rest(tmp_path):
    path = tmp_path / "site.toml"
    path.write_text('[egm]\nlockstep = true\nbridge_port = 7000\n[link]\ncell = "cell_b"\n')
    mine, shipped = load_link(path), load_link()
    assert mine.egm.lockstep and mine.egm.bridge_port == 7000 and mine.cell == "cell_b"
    assert not shipped.egm.lockstep
    assert (mine.bridge, mine.mock, mine.zenoh, mine.prefix) == (
        shipped.bridge, shipped.mock, shipped.zenoh, shipped.prefix)
    path.write_text("[egm]\nlockstp = true\n")
    with pytest.raises(LinkConfigError, match=r"site\.toml: egm\.lockstp: unknown key"):
        load_link(path)


def test_a_toml_syntax_error_is_one_line_naming_the_file_and_line(tmp_path):
    path = tmp_path / "link.toml"
    path.write_text(DEFAULT_LINK.read_text().replace('cell = "irb7600"', 'cell = "irb7600', 1))
    line = next(number for number, text in enumerate(path.read_text().splitlines(), 1)
                if text.startswith('cell = "irb7600') and not text.startswith('cell = "irb7600"'))
    with pytest.raises(LinkConfigError) as info:
        load_link(path)
    assert str(info.value).startswith(f"{path}:{line}: invalid TOML: ")
    assert "\n" not in str(info.value)


def test_joint_commands_refuse_what_they_cannot_trust():
    import numpy as np

    from robot.joint_command import JointCommand

    stamper = Stamper()
    good = JointCommand(1.0, 0.004, np.zeros((4, 7)), np.zeros((4, 7)), np.zeros((4, 7)))
    received = decode_joint_command(encode_joint_command(good, stamper, "me"))
    assert received.seq == 1 and received.source == "me" and received.command.positions.shape == (4, 7)
    bad = good.positions.copy()
    bad[2, 3] = np.nan
    with pytest.raises(MessageError, match="non-finite"):
        decode_joint_command(encode_joint_command(JointCommand(1.0, 0.004, bad, bad * 0, bad * 0),
                                                  stamper, "me"))
    message = link_pb2.JointCommand(schema=2, axes=7, cycle=0.004)
    with pytest.raises(MessageError, match="schema"):
        decode_joint_command(message.SerializeToString())
    message = link_pb2.JointCommand(schema=1, axes=7, cycle=0.004, positions=[0.0] * 10,
                                    velocities=[0.0] * 10)
    with pytest.raises(MessageError, match="whole setpoints"):
        decode_joint_command(message.SerializeToString())
    with pytest.raises(MessageError):
        decode(link_pb2.BridgeStatus, b"\xff\xff\xff")


def test_aircraft_states_keep_non_finite_values_for_the_guard_but_not_in_t():
    """The cueing stage's input guard handles a NaN force; a NaN time cannot be ordered."""
    import math

    from aircraft.sample import AircraftSample, FlightPhase
    from robot.link.messages import decode_aircraft_state, encode_aircraft_state

    def state(**values):
        fields = dict(t=1.0, fx=0.0, fy=0.0, fz=-9.81, p=0.0, q=0.0, r=0.0, pdot=0.0, qdot=0.0,
                      rdot=0.0, phi=0.0, theta=0.0, psi=0.0, lat=0.77, lon=0.45, alt_msl=100.0,
                      alt_agl=0.0, climb_rate=0.0, airspeed=0.0, groundspeed=0.0, mach=0.0,
                      nz=1.0, wow=True, phase=FlightPhase.GROUND)
        return encode_aircraft_state(AircraftSample(**{**fields, **values}), Stamper())

    assert math.isnan(decode_aircraft_state(state(fx=math.nan)).fx)
    for t in (math.nan, math.inf, -math.inf):
        with pytest.raises(MessageError, match="non-finite t"):
            decode_aircraft_state(state(t=t))
