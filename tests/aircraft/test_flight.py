"""The flight loop on the mock model: divergence stops the flight, the recording stays valid."""

import math
import textwrap

import pytest

from aircraft.errors import FlightDiverged
from aircraft.flight import ScenarioTimeout, fly
from aircraft.mock_model import MockFlightModel, MotionScript
from aircraft.recording import RunRecorder, read_events, read_run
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
