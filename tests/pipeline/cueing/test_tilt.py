"""Tilt coordination: the rate never exceeds its limit, the target is reached."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aircraft.flight_model import InitialCondition
from aircraft.mock_model import MockFlightModel, MotionScript
from aircraft.units import G0
from pipeline.cueing.config import load_config
from pipeline.cueing.tilt import TiltCoordinator
from pipeline.cueing.washouts.registry import make_stage


def test_rate_never_above_the_limit_and_target_reached():
    tilt = TiltCoordinator(math.radians(3.0), 1 / 60)
    targets = np.zeros((600, 2))
    targets[10:, 0] = math.radians(5.0)
    targets[10:300, 1] = -math.radians(8.0)
    out = tilt.run(targets)
    assert np.abs(out[:, 2:]).max() <= math.radians(3.0) * (1 + 1e-12)
    assert out[-1, 0] == pytest.approx(math.radians(5.0))
    assert out[-1, 1] == pytest.approx(0.0, abs=1e-12)


def test_streaming_equals_batch():
    targets = np.random.default_rng(3).normal(0, 0.1, size=(200, 2))
    a, b = TiltCoordinator(), TiltCoordinator()
    assert np.array([a.step(*t) for t in targets]) == pytest.approx(b.run(targets), abs=1e-15)


RATE_LIMIT = math.radians(3.0)  # the default limit [rad/s], below the canal threshold
DT = 1 / 60
# Rounding of the angle's accumulated sum: far below one frame's step of 8.7e-4 rad.
ROUNDING = 1e-12
IC = InitialCondition(lat=0.7778, lon=0.4551, terrain_msl=95.7, heading=1.4655,
                      alt_agl=300.0, airspeed=50.0, ground=False)


def _step_targets(axis: int, sign: float) -> np.ndarray:
    """A step of 6° on one axis (0 roll, 1 pitch) at frame 10, back to 0 at frame 250: both
    directions of travel, each longer than the 2 s the limited rate needs."""
    targets = np.zeros((400, 2))
    targets[10:250, axis] = sign * math.radians(6.0)
    return targets


def _angle_rates(start: tuple[float, float], angles: np.ndarray) -> np.ndarray:
    """|Δangle|/dt per frame from the starting tilt, (N, 2) [rad/s]."""
    return np.abs(np.diff(np.vstack([start, angles]), axis=0)) / DT


@pytest.mark.parametrize("form", ["streaming", "batch"])
@pytest.mark.parametrize("sign", [1.0, -1.0])
@pytest.mark.parametrize("axis", [0, 1])
def test_angle_itself_moves_no_faster_than_the_limit(axis, sign, form):
    """The tilt angles' own frame-to-frame change, not the reported rate, stays within 3°/s
    for steps up and down on roll and on pitch; the angle still reaches each target."""
    targets = _step_targets(axis, sign)
    tilt = TiltCoordinator()
    if form == "streaming":
        angles = np.array([tilt.step(*target)[:2] for target in targets])
    else:
        angles = tilt.run(targets)[:, :2]
    rates = _angle_rates((0.0, 0.0), angles)
    assert rates.max() <= RATE_LIMIT + ROUNDING
    assert rates[:, axis].max() == pytest.approx(RATE_LIMIT)
    assert angles[249, axis] == pytest.approx(sign * math.radians(6.0))
    assert angles[-1] == pytest.approx((0.0, 0.0), abs=1e-12)


@pytest.mark.parametrize("form", ["streaming", "batch"])
def test_angle_moves_no_faster_than_the_limit_from_a_tilted_start(form):
    """Started tilted (reset), both axes travel at once the other way across zero."""
    tilt = TiltCoordinator()
    start = (math.radians(4.0), -math.radians(5.0))
    tilt.reset(*start)
    targets = np.tile((-math.radians(4.0), math.radians(5.0)), (300, 1))
    if form == "streaming":
        angles = np.array([tilt.step(*target)[:2] for target in targets])
    else:
        angles = tilt.run(targets)[:, :2]
    rates = _angle_rates(start, angles)
    assert rates.max() <= RATE_LIMIT + ROUNDING
    assert rates.max(axis=0) == pytest.approx((RATE_LIMIT, RATE_LIMIT))
    assert angles[-1] == pytest.approx(targets[-1])


@pytest.mark.parametrize("form", ["streaming", "batch"])
@pytest.mark.parametrize("sign", [1.0, -1.0])
@pytest.mark.parametrize("axis", [0, 1])
def test_cueing_stage_tilt_moves_no_faster_than_the_limit(axis, sign, form):
    """Through the whole cueing stage (optimal washout, shipped configuration): a 3 m/s²
    surge (pitch tilt) or sway (roll tilt) step held 5 s, either sign, makes the washout ask
    for more than 3°/s; the tilt the stage outputs changes by at most 3°/s a frame."""
    force_axis = 1 - axis  # roll tilt renders sway (f_y), pitch tilt renders surge (f_x)

    def motion(t):
        f = [0.0, 0.0, -G0]
        if 1.0 <= t < 6.0:
            f[force_axis] += sign * 3.0
        return tuple(f), (0.0, 0.0, 0.0)

    model = MockFlightModel(MotionScript(motion))
    samples = [model.start(IC)] + [model.step(model.trim_controls()) for _ in range(600)]
    stage = make_stage("optimal", load_config())
    if form == "streaming":
        stage.reset(samples[0])
        angles = np.array([stage.step(s).tilt for s in samples])
    else:
        angles = stage.run(samples).tilt
    rates = _angle_rates(angles[0], angles[1:])
    assert rates.max() <= RATE_LIMIT + ROUNDING
    assert rates[:, axis].max() == pytest.approx(RATE_LIMIT)
    assert np.abs(angles[:, axis]).max() > math.radians(2.0)


@given(start=st.tuples(st.floats(-0.5, 0.5), st.floats(-0.5, 0.5)),
       segments=st.lists(st.tuples(st.floats(-0.6, 0.6), st.floats(-0.6, 0.6),
                                   st.integers(1, 900)), min_size=1, max_size=6),
       rate_deg=st.floats(0.5, 10.0), accel_deg=st.floats(1.0, 30.0), streaming=st.booleans())
@settings(max_examples=150, deadline=None)
def test_held_targets_are_reached_within_the_rate_and_acceleration_limits(
        start, segments, rate_deg, accel_deg, streaming):
    """Targets held for a while each, from any tilted start, at any limits: the angle's own
    rate stays within the rate limit, changes by no more than the acceleration limit allows
    in a frame, and a target held long enough is reached, from rest without overshooting."""
    dt = 1 / 60
    rate, accel = math.radians(rate_deg), math.radians(accel_deg)
    tilt = TiltCoordinator(rate, dt, accel)
    tilt.reset(*start)
    targets = np.vstack([np.tile([roll, pitch], (n, 1)) for roll, pitch, n in segments])
    out = np.array([tilt.step(*t) for t in targets]) if streaming else tilt.run(targets)
    angles = np.vstack([start, out[:, :2]])
    rates = np.vstack([[0.0, 0.0], np.diff(angles, axis=0) / dt])
    assert np.abs(rates).max() <= rate * (1 + 1e-9) + 1e-12
    assert np.abs(np.diff(rates, axis=0)).max() <= accel * dt * (1 + 1e-9) + 1e-12
    first, at, moving = 0, np.array(start), np.zeros(2)
    for roll, pitch, n in segments:
        target = np.array((roll, pitch))
        piece = out[first:first + n, :2]
        needed = (np.abs(moving).max() / accel + np.abs(target - at).max() / rate
                  + 2 * rate / accel + 0.2)
        if n * dt >= needed:
            assert np.abs(piece[-1] - target).max() < 1e-9
            if not moving.any():  # from rest: no overshoot (moving, it may have to pass)
                beyond = (piece - target) * np.sign(target - at)
                assert beyond.max() <= 1e-12
        at, moving = piece[-1], out[first + n - 1, 2:]
        first += n


@pytest.mark.parametrize("form", ["step", "run"])
def test_the_reported_rates_are_the_angles_own_derivative(form):
    """What the coordinator reports as its rates is what its angles do, frame by frame."""
    dt = 1 / 60
    tilt = TiltCoordinator(math.radians(4.0), dt, acceleration_limit=math.radians(400.0))
    assert tilt.rate_limit == math.radians(4.0)
    tilt.reset(0.02, -0.03)
    targets = np.random.default_rng(8).normal(0, 0.05, size=(300, 2))
    out = np.array([tilt.step(*t) for t in targets]) if form == "step" else tilt.run(targets)
    angles = np.vstack([[0.02, -0.03], out[:, :2]])
    assert np.abs(np.diff(angles, axis=0) / dt - out[:, 2:]).max() < 1e-9
    assert np.abs(out[:, 2:]).max() > 0.5 * math.radians(4.0)


def test_reset_without_a_tilt_is_level():
    tilt = TiltCoordinator()
    tilt.reset(0.1, -0.2)
    tilt.reset()
    assert (tilt.roll, tilt.pitch) == (0.0, 0.0)
    assert tilt.step(0.0, 0.0) == (0.0, 0.0, 0.0, 0.0)
