"""The MPC's prediction of the aircraft's input over its horizon: held when steady, a ramp's
slope carried forward and levelled off, a sinusoid's near future better than holding it."""

import numpy as np
import pytest

from aircraft.flight_model import FRAME_DT
from pipeline.mpc.prediction import InputPredictor
from pipeline.mpc.problem import STEPS

STARTS = np.concatenate(([0.0], np.cumsum(STEPS)[:-1]))
HOLD = (1e6,) * 6


def _predict(predictor, signal, frames):
    """Feed ``signal(t)`` (6,) for ``frames`` frames; the last frame's rows."""
    for k in range(frames):
        rows = predictor.rows(signal(k * FRAME_DT))
    return rows


def test_a_steady_input_is_held():
    predictor = InputPredictor(np.array(STEPS), HOLD, (1.0,) * 6)
    u = np.array((0.3, -0.2, 1.0, 0.05, -0.01, 0.02))
    predictor.reset(u)
    rows = _predict(predictor, lambda t: u, 10)
    assert np.allclose(rows, u, atol=1e-9)


def test_a_ramp_is_carried_forward_and_levels_off_at_slope_times_trend():
    trend = 0.5
    predictor = InputPredictor(np.array(STEPS), HOLD, (trend,) * 6)
    predictor.reset(np.zeros(6))
    slope = np.array((1.0, 0, 0, 0, 0, -2.0))
    frames = 20
    rows = _predict(predictor, lambda t: slope * t, frames)
    now = slope * (frames - 1) * FRAME_DT
    expected = now + slope * trend * (1 - np.exp(-STARTS / trend))[:, None]
    assert np.allclose(rows, expected, atol=1e-9)
    assert np.abs(rows[-1] - now).max() <= np.abs(slope).max() * trend + 1e-12


def test_without_a_trend_the_input_is_held_and_decays_at_its_rate():
    decay = (1e6, 1e6, 0.3, 1e6, 1e6, 1e6)
    predictor = InputPredictor(np.array(STEPS), decay, (0.0,) * 6)
    predictor.reset(np.zeros(6))
    rows = _predict(predictor, lambda t: np.full(6, t), 30)
    now = 29 * FRAME_DT
    assert np.allclose(rows[:, 0], now)
    assert np.allclose(rows[:, 2], now * np.exp(-STARTS / 0.3))


@pytest.mark.parametrize("omega", [0.5, 1.0, 2.0])
def test_a_sinusoids_next_half_second_is_predicted_better_than_by_holding_it(omega):
    near = STARTS <= 0.5
    errors = {}
    for trend in (0.0, 1.0):
        predictor = InputPredictor(np.array(STEPS), HOLD, (trend,) * 6)
        predictor.reset(np.zeros(6))
        worst = 0.0
        for k in range(int(2 * np.pi / omega / FRAME_DT)):
            t = k * FRAME_DT
            rows = predictor.rows(np.full(6, np.sin(omega * t)))
            truth = np.sin(omega * (t + STARTS[near]))
            if k >= 4:  # the slope's window filled
                worst = max(worst, np.abs(rows[near, 0] - truth).max())
        errors[trend] = worst
    assert errors[1.0] < 0.6 * errors[0.0], errors
