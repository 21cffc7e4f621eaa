"""The runway frame: conversions, the LROP runway geometry, the runway rectangle."""

import math

import pytest

from aircraft.errors import ConfigError
from aircraft.runway import runway


def test_round_trip():
    """to_geodetic inverts to_local to well under a millimetre."""
    rw = runway("LROP/08R")
    for x, y in [(0, 0), (3500, 0), (-3000, 1500), (4500, -800)]:
        lat, lon = rw.to_geodetic(x, y)
        xb, yb = rw.to_local(lat, lon)
        assert (xb, yb) == pytest.approx((x, y), abs=1e-3)


def test_opposite_end_lies_on_the_centre_line():
    """26L is about 3500 m down the 08R centre line: course and distances agree with the data."""
    rw08, rw26 = runway("LROP/08R"), runway("LROP/26L")
    x, y = rw08.to_local(rw26.lat, rw26.lon)
    assert x == pytest.approx(3500, abs=25)
    assert abs(y) < 5
    assert math.degrees(rw26.course - rw08.course) == pytest.approx(180.0)


def test_08l_is_north_of_08r():
    """08L lies about 1265 m left (north) of 08R and 717 m further east, as published."""
    rw08r, rw08l = runway("LROP/08R"), runway("LROP/08L")
    x, y = rw08r.to_local(rw08l.lat, rw08l.lon)
    assert y == pytest.approx(-1265, abs=60)
    assert x == pytest.approx(717, abs=60)


def test_contains():
    rw = runway("LROP/08R")
    assert rw.contains(100, 20)
    assert not rw.contains(100, 25)
    assert not rw.contains(-1, 0)
    assert not rw.contains(3501, 0)


def test_unknown_runway():
    with pytest.raises(ConfigError, match="unknown runway 'LROP/09'"):
        runway("LROP/09")
