"""The cueing stage end to end on scripted input: streaming equals batch, steady starts,
the coordinated turn, bad input."""

import math

import numpy as np
import pytest

from aircraft.flight_model import InitialCondition
from aircraft.mock_model import MockFlightModel, MotionScript
from pipeline.cueing.config import load_config
from pipeline.cueing.lti import DiscreteLTI
from pipeline.cueing.stage import CueingStage
from pipeline.cueing.washouts.base import ACCELERATION, OUTPUTS, Washout
from pipeline.cueing.washouts.registry import ALGORITHMS, make_stage
from pipeline.errors import WashoutOverflow

G0 = 9.80665
IC = InitialCondition(lat=0.7778, lon=0.4551, terrain_msl=95.7, heading=1.4655,
                      alt_agl=300.0, airspeed=50.0, ground=False)


@pytest.fixture(scope="module")
def config():
    return load_config()


def _samples(script, seconds):
    model = MockFlightModel(script)
    out = [model.start(IC)]
    out += [model.step(model.trim_controls()) for _ in range(int(seconds * 60))]
    return out


def _manoeuvres(t):
    f = (1.5 * math.sin(0.4 * t) + (2.0 if t > 5 else 0.0), 0.8 * math.sin(1.3 * t),
         -G0 + 2.0 * math.sin(0.7 * t))
    w = (0.2 * math.sin(0.9 * t), 0.05 * math.sin(0.5 * t), 0.1 * math.sin(0.3 * t))
    return f, w


@pytest.mark.parametrize("algo", ALGORITHMS)
def test_streaming_equals_batch(config, algo):
    """The same samples through step() and run() give the same cues within 1e-9."""
    samples = _samples(MotionScript(_manoeuvres), 40)
    streaming = make_stage(algo, config)
    streaming.reset(samples[0])
    cues = [streaming.step(s) for s in samples]
    series = make_stage(algo, config).run(samples)
    for name in ("position", "velocity", "acceleration", "attitude", "angular_velocity",
                 "angular_acceleration", "tilt", "tilt_rate", "f_simulator", "omega_simulator",
                 "sensed_aircraft", "sensed_simulator"):
        streamed = np.array([getattr(c, name) for c in cues])
        assert np.abs(streamed - getattr(series, name)).max() < 1e-9, name


def _turn(bank_deg=30.0, speed=50.0):
    """A steady coordinated turn: f along the body z axis only, rates of the turn."""
    phi = math.radians(bank_deg)
    omega = G0 * math.tan(phi) / speed
    return MotionScript(lambda t: ((0.0, 0.0, -G0 / math.cos(phi)),
                                   (0.0, omega * math.sin(phi), omega * math.cos(phi))))


@pytest.mark.parametrize("algo", ALGORITHMS)
def test_steady_start_does_not_jump(config, algo):
    """Starting in a steady turn, the filters start settled: the head does not move."""
    series = make_stage(algo, config).run(_samples(_turn(), 5))
    assert np.abs(series.velocity).max() < 1e-9
    assert np.abs(series.angular_velocity).max() < 1e-9
    assert np.abs(series.sensed_simulator - series.sensed_simulator[0]).max() < 1e-9


@pytest.mark.parametrize("algo", ALGORITHMS)
def test_coordinated_turn_has_no_false_lateral_or_roll_cue(config, algo):
    """Entering and holding a coordinated turn: the aircraft pilot feels no lateral specific
    force, and neither does the simulator pilot; no roll cue above threshold appears."""
    level = MotionScript.level().motion
    turn = _turn().motion
    samples = _samples(MotionScript(lambda t: turn(t) if t >= 5 else level(t)), 60)
    series = make_stage(algo, config).run(samples)
    steady = series.t > 40
    assert np.abs(series.f_aircraft[:, 1]).max() == 0.0
    assert np.abs(series.f_simulator[steady, 1]).max() < 0.05
    assert np.abs(series.sensed_simulator[steady, 1]).max() < 0.17
    assert np.abs(series.sensed_simulator[:, 3]).max() < 2.0


@pytest.mark.parametrize("algo", ALGORITHMS)
def test_bad_input_holds_then_returns_to_neutral(config, algo):
    """NaN and absurd rows: every output stays finite and bounded, the frames are marked
    held, an event is recorded, and the head returns smoothly to neutral."""

    def script(t):
        f, w = _manoeuvres(t)
        if 10.0 <= t < 11.0:
            return (math.nan, f[1], f[2]), w
        if 11.0 <= t < 40.0:
            return (1e6, 0.0, -G0), (50.0, 0.0, 0.0)
        return f, w

    series = make_stage(algo, config).run(_samples(MotionScript(script), 40))
    for name in ("position", "attitude", "f_simulator", "sensed_simulator"):
        assert np.isfinite(getattr(series, name)).all()
    assert series.held[(series.t >= 10.0) & (series.t < 40.0)].all()
    assert not series.held[series.t < 10.0].any()
    assert [e.kind for e in series.events] == ["input-rejected"]
    assert "t=10.000 s: fx is not finite" in series.events[0].message
    assert np.abs(series.position[-1]).max() < 0.02
    fault = np.argmax(series.t >= 10.0)
    assert np.abs(series.attitude[-1]).max() < max(math.radians(5.0),
                                                   0.5 * np.abs(series.attitude[fault]).max())
    step = np.abs(np.diff(series.position, axis=0)).max()
    assert step < 0.01  # no jump: at most 1 cm per frame


def test_input_resumes_after_recovery(config):
    def script(t):
        f, w = _manoeuvres(t)
        return ((math.inf, f[1], f[2]), w) if 5.0 <= t < 5.5 else (f, w)

    series = make_stage("optimal", config).run(_samples(MotionScript(script), 20))
    assert [e.kind for e in series.events] == ["input-rejected", "input-resumed"]
    assert not series.held[-1]


def test_spike_filter_removes_a_one_sample_touchdown_spike(config):
    import dataclasses

    spiky = dataclasses.replace(config, spike_threshold=15.0)

    def script(t):
        spike = abs(t - 3.0) < 1 / 120
        return ((0.0, 0.0, -G0 * (4.0 if spike else 1.0)), (0.0, 0.0, 0.0))

    samples = _samples(MotionScript(script), 6)
    with_filter = make_stage("classical", spiky).run(samples)
    without = make_stage("classical", config).run(samples)
    assert [e.kind for e in with_filter.events] == ["spike-removed"]
    assert np.abs(with_filter.acceleration).max() < 1e-9 < np.abs(without.acceleration).max()


def test_the_band_limit_spreads_a_touchdown_jolt_over_frames_the_robot_can_follow(config):
    """A touchdown-like jolt (roll rate 0.06 rad/s and 1.3 m/s² of heave for two frames):
    with the shipped band limit the third differences of the cue's attitude and position
    (its jerk) are a fraction of what they are without it, and the jolt is not lost: the
    heave excursion is as large, the roll excursion (a two-frame pulse, spread over several)
    about half as large (above 0.4 of it)."""
    import dataclasses

    def script(t):
        jolt = 3.0 <= t < 3.0 + 2 / 60
        return ((0.0, 0.0, -G0 - (1.3 if jolt else 0.0)), (0.06 if jolt else 0.0, 0.0, 0.0))

    samples = _samples(MotionScript(script), 5)
    limited = make_stage("optimal", config).run(samples)
    raw = make_stage("optimal", dataclasses.replace(config, band_limit=None)).run(samples)

    def jerk(x):
        return np.abs(np.diff(x, 3, axis=0)).max() * 60**3

    assert jerk(limited.attitude[:, 0]) < 0.3 * jerk(raw.attitude[:, 0])
    assert jerk(limited.position[:, 2]) < 0.3 * jerk(raw.position[:, 2])
    def peak(x):
        return np.abs(x).max()

    assert peak(limited.position[:, 2]) == pytest.approx(peak(raw.position[:, 2]), rel=0.15)
    assert peak(limited.attitude[:, 0]) > 0.4 * peak(raw.attitude[:, 0])


class _Overflowing(Washout):
    """A heave state that grows tenfold a frame: finite matrices, an output that overflows."""

    name = "overflowing"

    def system(self, dt):
        b, c = np.zeros((1, 6)), np.zeros((OUTPUTS, 1))
        b[0, 0] = 1.0
        c[ACCELERATION.start + 2, 0] = 1.0
        return DiscreteLTI(np.array([[1e10]]), b, c, np.zeros((OUTPUTS, 6)), dt)


def test_a_washout_whose_output_overflows_is_an_error_not_nan_cues(config):
    """Streaming and batch stop at the first frame whose washout output is not finite."""
    samples = _samples(MotionScript(_manoeuvres), 3)
    stage = CueingStage(_Overflowing(), config.scaling)
    with pytest.raises(WashoutOverflow, match="overflowing washout's output is not finite"):
        stage.run(samples)
    stage.reset(samples[0])
    with pytest.raises(WashoutOverflow) as streamed:
        for s in samples[1:]:
            stage.step(s)
    assert 0 < streamed.value.t < 3
