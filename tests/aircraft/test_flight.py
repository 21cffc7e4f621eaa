"""The flight loop on the mock model: divergence stops the flight, the recording stays valid."""

import math
import textwrap

import pytest

from aircraft.errors import FlightDiverged
from aircraft.flight import ScenarioTimeout, fly
from aircraft.mock_model import MockFlightModel, MotionScript
from aircraft.recording import RunRecorder, read_controls, read_events, read_run
from aircraft.scenario import load_scenario

TEXT = """\
name = "mock-test"
description = "mock flight"
aircraft = "c172p"
runway = "LROP/08R"
nominal_duration_s = 5
max_duration_s = {max_duration}

[initial]
start = "airborne"
height_ft = 1000
airspeed_kt = 90

[[phase]]
kind = "timed"
name = "hold"
duration_s = 5
"""


def _scenario(tmp_path, max_duration=60):
    path = tmp_path / "mock.toml"
    path.write_text(textwrap.dedent(TEXT.format(max_duration=max_duration)))
    return load_scenario(str(path))


def test_flight_records_every_frame(tmp_path):
    with RunRecorder(tmp_path / "run.db") as rec:
        result = fly(_scenario(tmp_path), lambda name: MockFlightModel(MotionScript.level()),
                     recorder=rec)
    info, samples = read_run(tmp_path / "run.db")
    assert info.status == "completed"
    assert len(samples) == len(result.samples) == 5 * 60 + 1
    assert read_events(tmp_path / "run.db", info.id)[0][1:] == ("phase", "hold")


def test_flight_records_the_controls_each_frame_was_flown_with(tmp_path):
    flown = []

    class Logged(MockFlightModel):
        def step(self, controls):
            flown.append(controls)
            return super().step(controls)

    with RunRecorder(tmp_path / "run.db") as rec:
        fly(_scenario(tmp_path), lambda name: Logged(MotionScript.level()), recorder=rec)
    info, samples = read_run(tmp_path / "run.db")
    assert read_controls(tmp_path / "run.db", info.id) == list(enumerate(flown, start=1))
    assert len(flown) == len(samples) - 1


def test_nan_mid_flight_stops_with_a_valid_partial_recording(tmp_path):
    """NaN in fz at t = 2 s: FlightDiverged names time and signal; 2 s of frames are kept."""

    def script(t):
        return ((0.0, 0.0, math.nan if t >= 2.0 else -9.80665), (0.0, 0.0, 0.0))

    with RunRecorder(tmp_path / "run.db") as rec:
        with pytest.raises(FlightDiverged, match=r"t=2\.000 s: fz = nan") as info:
            fly(_scenario(tmp_path), lambda name: MockFlightModel(MotionScript(script)), recorder=rec)
    assert info.value.signal == "fz"
    run, samples = read_run(tmp_path / "run.db")
    assert run.status == "diverged" and "fz" in run.message
    assert len(samples) == 120
    assert all(math.isfinite(s.fz) for s in samples)


def test_timeout(tmp_path):
    with pytest.raises(ScenarioTimeout, match="did not finish within 2 s"):
        fly(_scenario(tmp_path, max_duration=2), lambda n: MockFlightModel(MotionScript.level()))


@pytest.mark.parametrize("axis, signal", [(0, "pdot"), (1, "qdot"), (2, "rdot")])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_angular_acceleration_beyond_200_ends_the_flight(tmp_path, axis, signal, sign):
    """A body rate that jumps by 3.4 rad/s in one frame at t = 2 s (±204 rad/s², the rate
    itself well inside its 10 rad/s bound) ends the flight with a one-line error naming the
    time and the angular acceleration; 3.3 rad/s (±198 rad/s²) flies to the end."""

    def jump(size):
        def script(t):
            rates = [0.0, 0.0, 0.0]
            rates[axis] = sign * size if t >= 2.0 - 1e-9 else 0.0
            return ((0.0, 0.0, -9.80665), tuple(rates))
        return MotionScript(script)

    assert fly(_scenario(tmp_path), lambda name: MockFlightModel(jump(3.3))).duration == 5.0
    with RunRecorder(tmp_path / "run.db") as rec:
        with pytest.raises(FlightDiverged) as info:
            fly(_scenario(tmp_path), lambda name: MockFlightModel(jump(3.4)), recorder=rec)
    message = str(info.value)
    assert info.value.signal == signal and "\n" not in message
    assert message.startswith(f"flight diverged at t=2.000 s: {signal} = {sign * 204:g} ")
    run, samples = read_run(tmp_path / "run.db")
    assert run.status == "diverged" and signal in run.message and len(samples) == 120
