"""The mock flight model: exactly 60 Hz, the scripted signals, consistent attitude."""

import math

import pytest

from aircraft.flight_model import FRAME_DT, InitialCondition
from aircraft.mock_model import MockFlightModel, MotionScript

IC = InitialCondition(lat=0.7778, lon=0.4551, terrain_msl=95.7, heading=0.5,
                      alt_agl=300.0, airspeed=50.0, ground=False)


def _fly(script, frames):
    model = MockFlightModel(script)
    out = [model.start(IC)]
    out += [model.step(model.trim_controls()) for _ in range(frames)]
    return out


def test_sixty_hertz_and_scripted_force():
    samples = _fly(MotionScript.surge_step(2.0, 1.0), 120)
    assert [s.t for s in samples] == pytest.approx([k * FRAME_DT for k in range(121)])
    assert samples[59].fx == 0.0 and samples[60].fx == 2.0
    assert all(s.fz == pytest.approx(-9.80665) for s in samples)


def test_constant_roll_rate_integrates_to_bank():
    """p = 0.1 rad/s for 2 s banks the aircraft by 0.2 rad; pdot is zero."""
    samples = _fly(MotionScript(lambda t: ((0.0, 0.0, -9.80665), (0.1, 0.0, 0.0))), 120)
    assert samples[-1].phi == pytest.approx(0.2, rel=1e-9)
    assert samples[-1].psi == pytest.approx(0.5)
    assert max(abs(s.pdot) for s in samples) < 1e-9


def test_angular_acceleration_is_the_rate_derivative():
    samples = _fly(MotionScript.sine(1, 0.2, 0.5, rotational=True), 120)
    k = 30
    expected = 0.2 * 2 * math.pi * 0.5 * math.cos(2 * math.pi * 0.5 * (samples[k].t - FRAME_DT / 2))
    assert samples[k].qdot == pytest.approx(expected, rel=1e-3)


def test_from_arrays_interpolates():
    script = MotionScript.from_arrays([0.0, 1.0], [[0, 0, -9.8], [1, 0, -9.8]], [[0, 0, 0]] * 2)
    samples = _fly(script, 60)
    assert samples[30].fx == pytest.approx(0.5)
