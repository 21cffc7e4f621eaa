"""FlightGear's native FDM datagrams, decoded field by field with the structure's own layout
(written out here from FlightGear's net_fdm.hxx, version 24, independently of the encoder)."""

from __future__ import annotations

import math
import socket
import struct

import numpy as np
import pytest

from aircraft.errors import OutputError
from aircraft.flight_model import Controls
from aircraft.flightgear import FDM_SIZE, FlightGearOutput, euler_rates, parse_address
from aircraft.sample import AircraftSample, FlightPhase

# (name, C type, count) in declaration order; uint32 'I', int32 'i', float 'f', double 'd'.
FIELDS = [("version", "I", 1), ("padding", "I", 1),
          ("longitude", "d", 1), ("latitude", "d", 1), ("altitude", "d", 1),
          *((name, "f", 1) for name in (
              "agl", "phi", "theta", "psi", "alpha", "beta", "phidot", "thetadot", "psidot",
              "vcas", "climb_rate", "v_north", "v_east", "v_down", "v_body_u", "v_body_v",
              "v_body_w", "A_X_pilot", "A_Y_pilot", "A_Z_pilot", "stall_warning", "slip_deg")),
          ("num_engines", "I", 1), ("eng_state", "I", 4),
          *((name, "f", 4) for name in ("rpm", "fuel_flow", "fuel_px", "egt", "cht", "mp_osi",
                                        "tit", "oil_temp", "oil_px")),
          ("num_tanks", "I", 1), ("fuel_quantity", "f", 4),
          ("num_wheels", "I", 1), ("wow", "I", 3), ("gear_pos", "f", 3),
          ("gear_steer", "f", 3), ("gear_compression", "f", 3),
          ("cur_time", "I", 1), ("warp", "i", 1), ("visibility", "f", 1),
          *((name, "f", 1) for name in ("elevator", "elevator_trim_tab", "left_flap",
                                        "right_flap", "left_aileron", "right_aileron",
                                        "rudder", "nose_wheel", "speedbrake", "spoilers"))]
SIZES = {"I": 4, "i": 4, "f": 4, "d": 8}


def decode(data: bytes) -> dict:
    """Each field read at its own offset, big-endian."""
    fields, offset = {}, 0
    for name, kind, count in FIELDS:
        values = [struct.unpack_from(">" + kind, data, offset + k * SIZES[kind])[0]
                  for k in range(count)]
        fields[name] = values[0] if count == 1 else values
        offset += SIZES[kind] * count
    assert offset == len(data), "the layout's length is the datagram's"
    return fields


def sample(t: float, lat: float, lon: float, **overrides) -> AircraftSample:
    values = dict(t=t, fx=0.8, fy=-0.3, fz=-9.6, p=0.05, q=-0.02, r=0.03, pdot=0.0, qdot=0.0,
                  rdot=0.0, phi=0.2, theta=0.05, psi=math.radians(84.0), lat=lat, lon=lon,
                  alt_msl=420.0, alt_agl=324.0, climb_rate=2.5, airspeed=48.0,
                  groundspeed=47.0, mach=0.14, nz=1.02, wow=False, phase=FlightPhase.CLIMB)
    values.update(overrides)
    return AircraftSample(**values)


@pytest.fixture
def listener():
    receiver = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    receiver.bind(("127.0.0.1", 0))
    receiver.settimeout(5.0)
    yield receiver
    receiver.close()


def test_the_datagrams_decode_to_the_samples_sent(listener):
    lat0, lon0 = math.radians(44.564499), math.radians(26.076599)
    dt = 1 / 60
    # 50 m/s toward 084 degrees true for ten frames.
    north_speed, east_speed = 50 * math.cos(math.radians(84)), 50 * math.sin(math.radians(84))
    meridian, normal = 6367382.0, 6388744.0  # WGS 84 radii near 44.56 N [m], to 1 m
    samples = [sample(k * dt, lat0 + north_speed * k * dt / (meridian + 420.0),
                      lon0 + east_speed * k * dt / ((normal + 420.0) * math.cos(lat0)))
               for k in range(10)]
    controls = Controls(elevator=-0.2, aileron=0.3, rudder=0.1, steer=0.05, throttle=(0.8,),
                        flaps=0.5, gear_down=True, brakes=0.0)
    with FlightGearOutput(listener.getsockname(), engines=1) as out:
        for s in samples:
            out.send(s, controls)
        received = [listener.recv(2048) for _ in samples]
    assert out.sent == 10 and out.failed == 0
    f32 = lambda v: float(np.float32(v))  # noqa: E731 - what a float field holds
    for s, data in zip(samples, received, strict=True):
        assert len(data) == FDM_SIZE == 408
        f = decode(data)
        assert f["version"] == 24
        assert (f["longitude"], f["latitude"], f["altitude"]) == (s.lon, s.lat, s.alt_msl)
        assert f["agl"] == f32(s.alt_agl)
        assert (f["phi"], f["theta"], f["psi"]) == (f32(s.phi), f32(s.theta), f32(s.psi))
        assert [f["phidot"], f["thetadot"], f["psidot"]] == [f32(v) for v in euler_rates(s)]
        assert f["vcas"] == pytest.approx(s.airspeed / 0.514444, rel=1e-6)
        assert f["climb_rate"] == pytest.approx(s.climb_rate / 0.3048, rel=1e-6)
        assert f["v_down"] == pytest.approx(-s.climb_rate / 0.3048, rel=1e-6)
        assert [f["A_X_pilot"], f["A_Y_pilot"], f["A_Z_pilot"]] == pytest.approx(
            [s.fx / 0.3048, s.fy / 0.3048, s.fz / 0.3048], rel=1e-6)
        assert f["num_wheels"] == 3 and f["wow"] == [0, 0, 0] and f["gear_pos"] == [1.0] * 3
        assert f["num_engines"] == 1
        # FlightGear's rudder is + nose right: robocue's (+ yaw left) with its sign turned.
        assert f["elevator"] == f32(-0.2) and f["rudder"] == f32(-0.1)
        assert (f["left_aileron"], f["right_aileron"]) == (f32(0.3), f32(-0.3))
        assert (f["left_flap"], f["right_flap"]) == (0.5, 0.5)
        assert f["padding"] == 0 and f["warp"] == 0
    # The velocity over the ground from the change of position (the first sample: its
    # ground speed along the heading).
    first, later = decode(received[0]), [decode(d) for d in received[1:]]
    assert first["v_north"] * 0.3048 == pytest.approx(47.0 * math.cos(math.radians(84.0)),
                                                      rel=1e-6)
    for f in later:
        assert f["v_north"] * 0.3048 == pytest.approx(north_speed, abs=0.01)
        assert f["v_east"] * 0.3048 == pytest.approx(east_speed, abs=0.01)
        # In body axes: mostly forward at this attitude (heading along the track).
        speed = math.hypot(f["v_body_u"], f["v_body_v"], f["v_body_w"]) * 0.3048
        assert speed == pytest.approx(math.hypot(50.0, 2.5), abs=0.02)
        assert f["v_body_u"] * 0.3048 > 49.0


def test_without_a_step_of_position_the_velocity_is_the_ground_speed_along_the_heading(listener):
    """The first sample, a repeated time, and a reset to the threshold (kilometres in a
    frame): the ground speed along the heading, not a difference over nothing or over the
    jump; ordinary flight: the change of position."""
    lat0, lon0 = math.radians(44.564499), math.radians(26.076599)
    psi = 0.5
    along = pytest.approx((3.0 * math.cos(psi), 3.0 * math.sin(psi)))
    far = sample(10.0, lat0 + 0.001, lon0 + 0.002, groundspeed=3.0, psi=psi)
    again = sample(10.0, lat0 + 0.001, lon0 + 0.002, groundspeed=3.0, psi=psi)
    back = sample(10.0 + 1 / 60, lat0, lon0, groundspeed=3.0, psi=psi)
    meridian = 6367382.0 + 420.0  # WGS 84 near 44.56 N, at 420 m [m], to 1 m
    on = sample(10.0 + 2 / 60, lat0 + 1.0 / meridian, lon0, groundspeed=60.0, psi=psi)
    with FlightGearOutput(listener.getsockname()) as out:
        assert out.velocity(far)[:2] == along  # nothing before
        out.send(far)
        assert out.velocity(again)[:2] == along  # the same time again
        assert out.velocity(back)[:2] == along  # the jump
        out.send(back)
        north, east, _ = out.velocity(on)  # 1 m north in a frame: 60 m/s north
        assert north == pytest.approx(60.0, abs=0.01) and east == pytest.approx(0.0, abs=1e-9)


def test_euler_rates_follow_the_attitude():
    """Level: the Euler rates are the body rates; banked 90 degrees, q turns the heading."""
    level = sample(0.0, 0.7, 0.4, phi=0.0, theta=0.0, p=0.1, q=0.2, r=0.3)
    assert euler_rates(level) == pytest.approx((0.1, 0.2, 0.3))
    banked = sample(0.0, 0.7, 0.4, phi=math.pi / 2, theta=0.0, p=0.0, q=0.2, r=0.0)
    assert euler_rates(banked) == pytest.approx((0.0, 0.0, 0.2), abs=1e-12)


@pytest.mark.parametrize("text", ["localhost", "host:", ":5550", "host:0", "host:70000",
                                  "host:55x"])
def test_a_bad_address_is_a_one_line_error(text):
    with pytest.raises(OutputError, match="HOST:PORT"):
        parse_address(text)


def test_addresses():
    assert parse_address("127.0.0.1:5550") == ("127.0.0.1", 5550)
    assert parse_address("[::1]:5550") == ("::1", 5550)


@pytest.mark.parametrize("host", ["no-such-host.invalid", "a..b", "x" * 70 + ".example"])
def test_an_unknown_or_malformed_host_is_a_one_line_error(host):
    with pytest.raises(OutputError, match="--flightgear"):
        FlightGearOutput((host, 5550))
