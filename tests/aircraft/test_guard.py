"""The input guard stops non-finite and absurd values before they go anywhere."""

import dataclasses
import math

import pytest

from aircraft.errors import FlightDiverged
from aircraft.guard import SampleGuard
from aircraft.sample import AircraftSample, FlightPhase


def level(**changes) -> AircraftSample:
    base = AircraftSample(t=12.5, fx=0.0, fy=0.0, fz=-9.81, p=0.0, q=0.0, r=0.0, pdot=0.0,
                          qdot=0.0, rdot=0.0, phi=0.0, theta=0.02, psi=1.46, lat=0.7778,
                          lon=0.4551, alt_msl=400.0, alt_agl=300.0, climb_rate=0.0,
                          airspeed=46.0, groundspeed=46.0, mach=0.14, nz=1.0, wow=False,
                          phase=FlightPhase.CRUISE)
    return dataclasses.replace(base, **changes)


def test_normal_sample_passes():
    sample = level()
    assert SampleGuard().check(sample) is sample


@pytest.mark.parametrize("field", ["fx", "q", "alt_agl", "airspeed", "lat"])
def test_nan_names_time_and_signal(field):
    with pytest.raises(FlightDiverged) as info:
        SampleGuard().check(level(**{field: math.nan}))
    assert info.value.signal == field
    assert "t=12.500 s" in str(info.value) and field in str(info.value)


def test_infinity_is_caught():
    with pytest.raises(FlightDiverged, match="fz = -inf"):
        SampleGuard().check(level(fz=-math.inf))


def test_beyond_15_g():
    """|f| of 16 g is a crash or a divergence; 14 g passes."""
    SampleGuard().check(level(fz=-14 * 9.80665))
    with pytest.raises(FlightDiverged, match=r"\|f\|.*beyond 15 g"):
        SampleGuard().check(level(fz=-16 * 9.80665))


def test_absurd_rate_and_below_terrain():
    with pytest.raises(FlightDiverged, match="p = 12"):
        SampleGuard().check(level(p=12.0))
    with pytest.raises(FlightDiverged, match="below the terrain"):
        SampleGuard().check(level(alt_agl=-50.0))


G = 9.80665
# Each bound of GuardLimits with a value just beyond it and one just inside it, on one field
# at a time; the specific force is put on one axis alone (the others zero), so |f| is that
# value. (field, beyond, inside, the signal the error names)
BOUNDS = [
    *[(field, sign * (15 * G + 1e-6), sign * (15 * G - 1e-6), "|f|")
      for field in ("fx", "fy", "fz") for sign in (1.0, -1.0)],
    *[(field, sign * 10.001, sign * 9.999, field)
      for field in ("p", "q", "r") for sign in (1.0, -1.0)],
    *[(field, sign * 200.001, sign * 199.999, field)
      for field in ("pdot", "qdot", "rdot") for sign in (1.0, -1.0)],
    ("alt_agl", -10.001, -9.999, "alt_agl"),
    ("airspeed", 1200.001, 1199.999, "airspeed"),
]


def _alone(field: str, value: float) -> AircraftSample:
    """A level sample with ``field`` set to ``value`` (and no other specific force when the
    field is one of its axes)."""
    if field in ("fx", "fy", "fz"):
        return level(**{"fx": 0.0, "fy": 0.0, "fz": 0.0, field: value})
    return level(**{field: value})


@pytest.mark.parametrize("field, beyond, inside, signal", BOUNDS,
                         ids=[f"{b[0]}={b[1]:+g}" for b in BOUNDS])
def test_each_bound_alone_stops_just_beyond_and_passes_just_inside(field, beyond, inside, signal):
    """Every check works on its own: a value just beyond its bound stops the flight with a
    one-line error naming the time and the signal; the same field just inside passes."""
    inside_sample = _alone(field, inside)
    assert SampleGuard().check(inside_sample) is inside_sample
    with pytest.raises(FlightDiverged) as info:
        SampleGuard().check(_alone(field, beyond))
    message = str(info.value)
    assert info.value.signal == signal and info.value.t == 12.5
    assert "\n" not in message
    assert message.startswith(f"flight diverged at t=12.500 s: {signal} = ")


# Each bound's value itself: the limits are inclusive (a sample exactly at a bound passes).
AT_BOUNDS = [
    *[(field, sign * 15 * G) for field in ("fx", "fy", "fz") for sign in (1.0, -1.0)],
    *[(field, sign * 10.0) for field in ("p", "q", "r") for sign in (1.0, -1.0)],
    *[(field, sign * 200.0) for field in ("pdot", "qdot", "rdot") for sign in (1.0, -1.0)],
    ("alt_agl", -10.0),
    ("airspeed", 1200.0),
]


@pytest.mark.parametrize("field, value", AT_BOUNDS, ids=[f"{b[0]}={b[1]:+g}" for b in AT_BOUNDS])
def test_a_value_exactly_at_its_bound_passes(field, value):
    sample = _alone(field, value)
    assert SampleGuard().check(sample) is sample
