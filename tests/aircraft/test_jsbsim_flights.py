"""Real JSBSim flights: the LROP circuit lands, the physics reads right, failures are handled."""

import math
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from aircraft.errors import FlightDiverged, RecordingError, TrimFailure
from aircraft.flight import fly
from aircraft.jsbsim_model import JSBSimFlightModel
from aircraft.recording import RunRecorder, list_runs, read_run
from aircraft.scenario import load_scenario, shipped_scenarios
from aircraft.summary import summarise

pytestmark = pytest.mark.jsbsim

G0 = 9.80665
FT = 0.3048


def _scenario_file(tmp_path, body, name="test"):
    path = tmp_path / f"{name}.toml"
    path.write_text(textwrap.dedent(body))
    return load_scenario(str(path))


@pytest.fixture(scope="module")
def circuit(tmp_path_factory):
    path = tmp_path_factory.mktemp("circuit") / "circuit.db"
    with RunRecorder(path) as recorder:
        result = fly(load_scenario("lrop-08r-circuit"), JSBSimFlightModel, recorder=recorder)
    return result, path


def test_circuit_lands_on_08r(circuit):
    """Touchdown inside the 08R rectangle, sink below 6 ft/s, stop on the runway."""
    result, _ = circuit
    scenario = load_scenario("lrop-08r-circuit")
    summary = summarise(result.samples, scenario.runway)
    td = summary.touchdown
    assert td is not None
    assert scenario.runway.contains(td.x, td.y)
    assert td.x >= scenario.runway.displaced_threshold
    assert 0.0 < td.sink_rate < 6 * FT
    assert scenario.runway.contains(summary.stop_x, summary.stop_y)
    assert summary.final_groundspeed < 1.0


def test_circuit_lap_time_and_shape(circuit):
    """Lap between 6 and 10 minutes, 1000 ft circuit on the south side, no NaN anywhere."""
    result, _ = circuit
    scenario = load_scenario("lrop-08r-circuit")
    assert 6 * 60 <= result.duration <= 10 * 60
    heights = [s.alt_msl - scenario.runway.elevation for s in result.samples]
    assert max(heights) == pytest.approx(1000 * FT, abs=15)
    sides = [scenario.runway.to_local(s.lat, s.lon)[1] for s in result.samples]
    assert min(sides) > -60 and max(sides) > 1400
    values = np.array([[getattr(s, f) for f in ("fx", "fy", "fz", "p", "q", "r", "lat", "alt_msl")]
                       for s in result.samples])
    assert np.isfinite(values).all()
    assert [name for _, name in result.phase_log] == ["take-off", "circuit", "final", "roll-out"]


def test_circuit_recording_holds_every_frame(circuit):
    """The database holds duration × 60 (± 1) samples, spaced exactly 1/60 s."""
    result, path = circuit
    info, samples = read_run(path)
    assert info.status == "completed"
    assert abs(len(samples) - info.duration_s * 60) <= 1 + 1e-6
    assert samples == result.samples
    dt = np.diff([s.t for s in samples])
    assert dt == pytest.approx(np.full_like(dt, 1 / 60), abs=1e-9)


LEVEL_AND_TURN = """\
name = "turn"
description = "level flight, then a steady 30 degree coordinated turn"
aircraft = "c172p"
runway = "LROP/08R"
nominal_duration_s = 60

[initial]
start = "airborne"
x_m = -10000
height_ft = 3000
airspeed_kt = 100

[[phase]]
kind = "timed"
duration_s = 10

[[phase]]
kind = "timed"
duration_s = 50
bank_deg = 30
climb_fpm = 0
airspeed_kt = 100
"""


@pytest.fixture(scope="module")
def level_and_turn(tmp_path_factory):
    scenario = _scenario_file(tmp_path_factory.mktemp("turn"), LEVEL_AND_TURN)
    return fly(scenario, JSBSimFlightModel).samples


def test_trimmed_level_flight_reads_one_g(level_and_turn):
    """Trimmed level flight: f ≈ (0, 0, -9.81) m/s² within 0.2."""
    level = np.array([s.specific_force for s in level_and_turn if s.t <= 9.0])
    assert np.abs(level - (0.0, 0.0, -9.81)).max() < 0.2


def test_coordinated_turn_has_no_lateral_specific_force(level_and_turn):
    """Steady 30° turn: f_z ≈ -g/cos 30° within 1 %, f_y ≈ 0 within 0.1 m/s²."""
    steady = [s for s in level_and_turn if s.t >= 40.0]
    assert np.degrees([s.phi for s in steady]) == pytest.approx(30.0, abs=0.5)
    fz = np.array([s.fz for s in steady])
    assert fz == pytest.approx(-G0 / math.cos(math.radians(30)), rel=0.01)
    assert np.abs([s.fy for s in steady]).max() < 0.1


def test_cruise_load_factor_span(fly_jsbsim):
    """cruise-1c spans at least 0.5 g to 2.0 g in about 50 s."""
    result = fly_jsbsim("cruise-1c")
    nz = [s.nz for s in result.samples]
    assert min(nz) <= 0.5 and max(nz) >= 2.0
    assert min(nz) > 0.2 and max(nz) < 2.6
    assert result.duration == pytest.approx(50, abs=1)


def test_landing_2a_lands(fly_jsbsim):
    scenario = load_scenario("landing-2a")
    summary = summarise(fly_jsbsim("landing-2a").samples, scenario.runway)
    assert summary.touchdown is not None
    assert scenario.runway.contains(summary.touchdown.x, summary.touchdown.y)
    assert summary.touchdown.sink_rate < 6 * FT
    assert summary.duration == pytest.approx(50, abs=5)


@pytest.mark.parametrize("name", [n for n in shipped_scenarios() if n != "lrop-08r-circuit"])
def test_shipped_scenario_flies_to_the_end(fly_jsbsim, name):
    """Every shipped scenario finishes its phases within its nominal duration (± 20 %)."""
    scenario = load_scenario(name)
    result = fly_jsbsim(name)
    assert result.duration == pytest.approx(scenario.nominal_duration, rel=0.2)


def test_engine_failure_stops_the_engine(tmp_path):
    """The failed engine gives no thrust after the failure; the take-off still climbs away."""
    scenario = load_scenario("engine-failure-v1-vr")
    thrust = []

    class Probe(JSBSimFlightModel):
        def step(self, controls):
            sample = super().step(controls)
            thrust.append((sample.airspeed, self.read("propulsion/engine[0]/thrust-lbs"),
                           self.read("propulsion/engine[1]/thrust-lbs")))
            return sample

    result = fly(scenario, Probe)
    after = [(left, right) for v, left, right in thrust[-600:]]
    assert max(abs(left) for left, _ in after) < 0.1 * min(right for _, right in after)
    assert result.samples[-1].alt_agl > 150 * FT


def test_diverging_flight_stops_with_a_valid_recording(tmp_path):
    """Full nose-down elevator from 300 ft: the crash stops the flight with a one-line error,
    and every frame before it is in the database."""
    scenario = _scenario_file(tmp_path, """\
        name = "dive"
        description = "nose down into the ground"
        aircraft = "c172p"
        runway = "LROP/08R"
        nominal_duration_s = 60

        [initial]
        start = "airborne"
        height_ft = 300
        airspeed_kt = 90

        [[phase]]
        kind = "timed"
        duration_s = 60
        elevator = 1.0
        throttle = 1.0
        """)
    path = tmp_path / "dive.db"
    with RunRecorder(path) as recorder:
        with pytest.raises(FlightDiverged) as info:
            fly(scenario, JSBSimFlightModel, recorder=recorder)
    assert "\n" not in str(info.value)
    run, samples = read_run(path)
    assert run.status == "diverged"
    assert len(samples) == run.frames > 60
    assert samples[-1].t < info.value.t


def test_impossible_initial_condition(tmp_path):
    """An airborne start at 10 kt cannot be trimmed."""
    slow = LEVEL_AND_TURN.replace("airspeed_kt = 100\n\n[[", "airspeed_kt = 10\n\n[[")
    scenario = _scenario_file(tmp_path, slow)
    with pytest.raises(TrimFailure, match="c172p cannot be trimmed at 10 kt"):
        fly(scenario, JSBSimFlightModel)


def test_no_jsbsim_files_in_the_working_directory(tmp_path, monkeypatch):
    """c172x declares a CSV output: flying it leaves the working directory empty and the
    model's private scratch directory is removed on close."""
    monkeypatch.chdir(tmp_path)
    scratch = []

    def factory(name):
        model = JSBSimFlightModel(name)
        scratch.append(model.scratch)
        return model

    fly(load_scenario("takeoff-rotation").with_aircraft("c172x"), factory)
    assert os.listdir(tmp_path) == []
    assert not os.path.exists(scratch[0])


def _frames_committed(path) -> int:
    try:
        return list_runs(path)[0].frames
    except (RecordingError, IndexError):  # not created yet
        return 0


def test_sigterm_stops_a_flight_like_an_interrupt(tmp_path):
    """SIGTERM of ``robocue fly``: exit 143, the run recorded as interrupted up to there, and
    JSBSim's scratch directory removed."""
    temp, out = tmp_path / "tmp", tmp_path / "landing.db"
    temp.mkdir()
    env = {**os.environ, "TMPDIR": str(temp), "PYTHONPATH": str(Path(__file__).parents[2])}
    proc = subprocess.Popen(
        [sys.executable, "-m", "pipeline.cli", "fly", "landing-2a", "--realtime", "--out", str(out)],
        cwd=tmp_path, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        end = time.monotonic() + 60
        while _frames_committed(out) == 0:
            assert proc.poll() is None and time.monotonic() < end, "the flight did not start"
            time.sleep(0.05)
        assert [d for d in os.listdir(temp) if d.startswith("robocue-jsbsim-")]
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=30) == 143
        assert proc.stderr.read() == "robocue: terminated\n"
        (info,) = list_runs(out)
        assert info.status == "interrupted" and info.message == "stopped by SIGTERM"
        assert 0 < info.frames < 50 * 60
        assert os.listdir(temp) == []
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait(timeout=30)
        proc.stderr.close()
