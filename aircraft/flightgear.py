"""Out-the-window visuals: the aircraft's state to FlightGear in its native FDM format.

FlightGear slaved to an external flight model (``fgfs --fdm=external
--native-fdm=socket,in,60,,PORT,udp``) reads one ``FGNetFDM`` structure per UDP datagram:
version 24, 408 bytes, every field in network byte order (big-endian; doubles as 64-bit
IEEE 754, integers and floats as 32-bit), no padding beyond the structure's own ``padding``
word. FlightGear drops datagrams whose version is not its own.

What a sample gives, in FlightGear's units: geodetic position [rad, rad, m], height above
the terrain [m], Euler angles [rad] and their rates [rad/s] (from the body rates), calibrated
airspeed [kt], climb rate [ft/s], the velocity over the ground north, east, down [ft/s]
(north and east from the change of position since the previous sample, down from the climb
rate) and the same velocity in body axes [ft/s], the specific force at the pilot's eye
[ft/s²], weight on wheels on all three wheels, and, when given, the pilot's controls as
surface positions (FlightGear's rudder is + for the nose right, the negative of robocue's
and JSBSim's). Angle of attack, sideslip, engine and fuel data are not in a sample: sent as
zero (FlightGear draws the aircraft and the world from position and attitude).
"""

from __future__ import annotations

import math
import socket
import struct
import time

from aircraft.attitude import dcm
from aircraft.errors import OutputError
from aircraft.flight_model import Controls
from aircraft.sample import AircraftSample

FDM_VERSION = 24
"""The ``FG_NET_FDM_VERSION`` this module writes (FlightGear 2017.x to 2024.x)."""

MAX_ENGINES, MAX_WHEELS, MAX_TANKS = 4, 3, 4

FDM_FORMAT = (">II" "3d" "22f" "I" f"{MAX_ENGINES}I" f"{9 * MAX_ENGINES}f" "I" f"{MAX_TANKS}f"
              "I" f"{MAX_WHEELS}I" f"{3 * MAX_WHEELS}f" "Iif" "10f")
"""The structure in :mod:`struct` notation: header, position, the 22 floats from ``agl`` to
``slip_deg``, engines, tanks, wheels, environment, control surfaces."""

_PACKER = struct.Struct(FDM_FORMAT)
FDM_SIZE = _PACKER.size  # 408

FT = 0.3048
"""Metres per foot."""
KNOT = 1852.0 / 3600.0
"""Metres per second per knot."""
_WGS84_A, _WGS84_E2 = 6378137.0, 6.69437999014e-3
JUMP = 50.0
"""Speed [m/s] beyond twice the ground speed that a change of position must imply to count
as a jump rather than as flight."""


def _ground_radii(lat: float) -> tuple[float, float]:
    """Meridional and prime-vertical radii of curvature [m] of WGS 84 at latitude ``lat``."""
    w = 1.0 - _WGS84_E2 * math.sin(lat) ** 2
    return _WGS84_A * (1.0 - _WGS84_E2) / w ** 1.5, _WGS84_A / math.sqrt(w)


def euler_rates(s: AircraftSample) -> tuple[float, float, float]:
    """(φ̇, θ̇, ψ̇) [rad/s] from the body rates p, q, r at the sample's attitude."""
    sf, cf = math.sin(s.phi), math.cos(s.phi)
    ct = math.cos(s.theta)
    ct = math.copysign(max(abs(ct), 1e-6), ct)  # straight up or down: finite, not exact
    turn = s.q * sf + s.r * cf
    return s.p + turn * math.tan(s.theta), s.q * cf - s.r * sf, turn / ct


def encode(s: AircraftSample, velocity_ned: tuple[float, float, float],
           controls: Controls | None = None, engines: int = 1,
           unix_time: int | None = None, visibility: float = 20000.0) -> bytes:
    """One ``FGNetFDM`` datagram for ``s``; ``velocity_ned`` over the ground [m/s]."""
    phidot, thetadot, psidot = euler_rates(s)
    north, east, down = velocity_ned
    body = dcm(s.phi, s.theta, s.psi) @ (north, east, down)
    wow = int(bool(s.wow))
    c = controls or Controls()
    return _PACKER.pack(
        FDM_VERSION, 0,
        s.lon, s.lat, s.alt_msl,
        s.alt_agl, s.phi, s.theta, s.psi, 0.0, 0.0,
        phidot, thetadot, psidot, s.airspeed / KNOT, s.climb_rate / FT,
        north / FT, east / FT, down / FT, *(v / FT for v in body.tolist()),
        s.fx / FT, s.fy / FT, s.fz / FT,
        0.0, 0.0,
        min(max(engines, 0), MAX_ENGINES), *(0,) * MAX_ENGINES, *(0.0,) * (9 * MAX_ENGINES),
        0, *(0.0,) * MAX_TANKS,
        MAX_WHEELS, *(wow,) * MAX_WHEELS,
        *(1.0 if c.gear_down else 0.0,) * MAX_WHEELS, c.steer, 0.0, 0.0, *(0.0,) * MAX_WHEELS,
        int(time.time()) if unix_time is None else unix_time, 0, visibility,
        c.elevator, 0.0, c.flaps, c.flaps, c.aileron, -c.aileron, -c.rudder, c.steer, 0.0, 0.0)


def parse_address(text: str) -> tuple[str, int]:
    """``HOST:PORT`` (an IPv6 host in brackets) as (host, port); :class:`OutputError` if it
    is not one."""
    host, sep, port = text.rpartition(":")
    host = host[1:-1] if host.startswith("[") and host.endswith("]") else host
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise OutputError(f"--flightgear {text!r}: expected HOST:PORT with a port 1 to 65535")
    return host, int(port)


class FlightGearOutput:
    """Sends each frame's sample to FlightGear at ``address`` (host, port), one datagram a
    frame. A send that fails (no listener: ICMP refusals; a full buffer) is counted, never
    raised: the visuals must not stop the flight."""

    def __init__(self, address: tuple[str, int], engines: int = 1):
        host, port = address
        try:
            info = socket.getaddrinfo(host, port, type=socket.SOCK_DGRAM)[0]
            self._socket = socket.socket(info[0], socket.SOCK_DGRAM)
        except (OSError, UnicodeError) as exc:  # an unknown host; a malformed name
            raise OutputError(f"--flightgear {host}:{port}: "
                              f"{getattr(exc, 'strerror', None) or exc}") from None
        self._socket.setblocking(False)
        self._target = info[4]
        self.engines = engines
        self.sent = 0
        self.failed = 0
        self._last: AircraftSample | None = None

    def velocity(self, s: AircraftSample) -> tuple[float, float, float]:
        """North, east, down over the ground [m/s]: north and east from the position change
        since the last sample sent, down from the climb rate. Without a last sample, at a
        repeated time, or across a jump of position (a reset to the threshold, the date
        line) no faster than the ground speed allows: the ground speed along the heading."""
        last = self._last
        along = (s.groundspeed * math.cos(s.psi), s.groundspeed * math.sin(s.psi))
        if last is None or s.t <= last.t:
            return (*along, -s.climb_rate)
        meridian, normal = _ground_radii(s.lat)
        dt = s.t - last.t
        north = (s.lat - last.lat) * (meridian + s.alt_msl) / dt
        east = (s.lon - last.lon) * (normal + s.alt_msl) * math.cos(s.lat) / dt
        if math.hypot(north, east) > 2 * s.groundspeed + JUMP:
            north, east = along
        return north, east, -s.climb_rate

    def send(self, s: AircraftSample, controls: Controls | None = None) -> None:
        datagram = encode(s, self.velocity(s), controls, self.engines)
        self._last = s
        try:
            self._socket.sendto(datagram, self._target)
            self.sent += 1
        except OSError:
            self.failed += 1

    def close(self) -> None:
        self._socket.close()

    def __enter__(self) -> "FlightGearOutput":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
