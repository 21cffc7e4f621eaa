"""The forecast identified on the input's own past: a sinusoid goes on, a steady input and an
old step are held, a ramp levels off, and nothing an input does makes it run away."""

import numpy as np
import pytest

from aircraft.flight_model import FRAME_DT
from pipeline.mpc.identified import IdentifiedForecast
from pipeline.mpc.prediction import InputPredictor
from pipeline.mpc.problem import STEPS

FRAMES = np.maximum(np.rint(np.array(STEPS) / FRAME_DT).astype(int), 1)
FIRST = np.concatenate(([0], np.cumsum(FRAMES)[:-1]))
WINDOW = (3.0,) * 6
HOLD = (1e6,) * 6


def _step_means(signal, t_now):
    """Each horizon step's mean of ``signal`` over the frames it covers after t_now."""
    values = signal(t_now + np.arange(FRAMES.sum()) * FRAME_DT)
    return np.array([values[s:s + n].mean() for s, n in zip(FIRST, FRAMES, strict=True)])


def _feed(forecast, signal, seconds):
    """Push ``signal(t)`` (a number, on every channel) for ``seconds``; the last t."""
    for k in range(int(round(seconds / FRAME_DT)) + 1):
        forecast.push(np.full(6, signal(k * FRAME_DT)))
    return k * FRAME_DT


@pytest.mark.parametrize("omega", [0.631, 1.0, 1.585, 2.512])
def test_a_sinusoid_goes_on_over_the_horizon(omega):
    forecast = IdentifiedForecast(np.array(STEPS), WINDOW, (1.0,) * 6)
    forecast.reset(np.zeros(6))
    amplitude = 0.035

    def wave(t):
        return amplitude * np.sin(omega * t)

    t = _feed(forecast, wave, 8.0)
    rows = forecast.forecast()
    truth = _step_means(wave, t)
    ahead = np.cumsum(STEPS)
    error = np.abs(rows[:, 3] - truth) / amplitude
    # Fading from a memory of seconds: close over the first half second, and over the
    # horizon far closer than holding the present value.
    assert error[ahead <= 0.5].max() < 0.05
    held = np.abs(wave(t) - truth) / amplitude
    assert error.mean() < 0.5 * held.mean()
    assert np.allclose(rows[:, 3:], rows[:, 3:4])  # every rate channel alike


def test_a_steady_input_is_held():
    forecast = IdentifiedForecast(np.array(STEPS), WINDOW, (1.0,) * 6)
    u = np.array((0.3, -0.2, 1.0, 0.05, -0.01, 0.02))
    forecast.reset(u)
    for _ in range(5):
        forecast.push(u)
    assert np.allclose(forecast.forecast(), u, atol=1e-12)


def test_a_step_older_than_the_window_is_held():
    forecast = IdentifiedForecast(np.array(STEPS), WINDOW, (1.0,) * 6)
    forecast.reset(np.zeros(6))
    for _ in range(int(4.0 / FRAME_DT)):
        forecast.push(np.full(6, 1.0))
    assert np.abs(forecast.forecast() - 1.0).max() < 1e-12


@pytest.mark.parametrize("smoothing_frames", [1, 4])
def test_a_jump_the_model_did_not_foresee_is_held(smoothing_frames):
    """A unit jump (sudden, or over four frames) on an input with a little noise: while the
    jump is new the model cannot explain it, and the forecast does not run on with it."""
    forecast = IdentifiedForecast(np.array(STEPS), WINDOW, (1.0,) * 6)
    forecast.reset(np.zeros(6))
    rng = np.random.default_rng(7)
    worst = 0.0
    for k in range(int(6.0 / FRAME_DT)):
        level = np.clip((k - 180) / smoothing_frames, 0.0, 1.0)
        u = np.full(6, level) + 1e-6 * rng.standard_normal(6)
        forecast.push(u)
        if k >= 180 + smoothing_frames:
            worst = max(worst, np.abs(forecast.forecast() - u).max())
    assert worst < 0.1


def _forecast_after(signal, seconds=8.0):
    forecast = IdentifiedForecast(np.array(STEPS), WINDOW, (1.0,) * 6)
    forecast.reset(signal(0.0))
    for k in range(int(round(seconds / FRAME_DT)) + 1):
        t = k * FRAME_DT
        forecast.push(signal(t))
    return t, forecast.forecast()


def test_a_wave_below_the_floor_is_held():
    amplitude = 1e-5  # rad/s or m/s²: changes far below every channel's floor

    def wave(t):
        return np.full(6, amplitude * np.sin(t))

    t, rows = _forecast_after(wave)
    assert np.abs(rows - wave(t)).max() < 0.01 * amplitude


def test_noise_the_model_cannot_explain_is_nearly_held():
    sigma = 0.01
    noise = np.random.default_rng(5).standard_normal((1000, 6))

    def noisy(t):
        return 1.0 + sigma * noise[int(round(t / FRAME_DT))]

    t, rows = _forecast_after(noisy)
    # Trusted fully, the model fitted to the noise moves the forecast by 1.3 σ here.
    assert np.abs(rows - noisy(t)).max() < 0.8 * sigma


def test_a_growing_oscillation_is_forecast_fading():
    def growing(t):
        return np.full(6, 0.035 * np.exp(0.25 * t) * np.sin(2.0 * t))

    t, rows = _forecast_after(growing)
    amplitude_now = 0.035 * np.exp(0.25 * t)
    last_second = np.cumsum(STEPS) > 3.0
    # Carried on as identified it would be 2.7 times larger by then.
    assert np.abs(rows[last_second, 3]).max() < amplitude_now


def test_a_ramp_is_carried_for_about_its_trend_time_and_levels_off():
    trend = 1.0
    forecast = IdentifiedForecast(np.array(STEPS), WINDOW, (trend,) * 6)
    forecast.reset(np.zeros(6))
    slope = 0.5
    t = _feed(forecast, lambda t: slope * t, 5.0)
    rows = forecast.forecast()[:, 0]
    now = slope * t
    gained = rows - now
    assert np.all(np.diff(gained) >= -1e-12)  # it goes on rising ...
    assert gained[0] == 0.0  # the first step is this frame
    assert gained[1] == pytest.approx(slope * FRAME_DT, rel=0.2)  # ... at the ramp's slope
    # ... and levels off near the slope times the trend (a discrete first-order fade).
    assert slope * trend * 0.8 < gained[-1] < slope * trend * 1.2


def test_no_input_makes_the_forecast_run_away():
    rng = np.random.default_rng(11)
    forecast = IdentifiedForecast(np.array(STEPS), WINDOW, (1.0,) * 6)
    forecast.reset(np.zeros(6))
    worst = 0.0
    for k in range(int(20.0 / FRAME_DT)):
        kind = (k // 120) % 4
        if kind == 0:
            u = rng.standard_normal(6)  # white noise
        elif kind == 1:
            u = np.full(6, (-1.0) ** k)  # an alternation at the frame rate
        elif kind == 2:
            u = np.full(6, 1.0 if (k // 7) % 2 else -1.0)  # a square wave
        else:
            u = np.full(6, np.sin(0.3 * k) * np.exp(0.01 * (k % 120)))  # a growing wave
        forecast.push(u)
        rows = forecast.forecast()
        assert np.all(np.isfinite(rows))
        worst = max(worst, np.abs(rows).max())
    # The inputs stay within ±3.4: a forecast moves from the present input by at most the
    # span of its window.
    assert worst < 8.0


def test_the_predictor_forecasts_only_the_identified_channels():
    identify = (0.0, 0.0, 0.0, 3.0, 3.0, 0.0)
    predictor = InputPredictor(np.array(STEPS), HOLD, (0.0,) * 6, identify)
    predictor.reset(np.zeros(6))
    omega = 1.0
    for k in range(int(8.0 / FRAME_DT)):
        rows = predictor.rows(np.full(6, np.sin(omega * k * FRAME_DT)))
    t = k * FRAME_DT
    assert np.allclose(rows[:, [0, 1, 2, 5]], np.sin(omega * t))  # held
    truth = _step_means(lambda s: np.sin(omega * s), t)
    ahead = np.cumsum(STEPS) <= 0.5
    assert np.abs(rows[ahead, 3] - truth[ahead]).max() < 0.05
    assert np.abs(rows[ahead, 4] - truth[ahead]).max() < 0.05


@pytest.mark.parametrize("omega", [0.1, 0.2, 0.3, 0.5])
def test_a_slow_wave_seen_over_part_of_its_period_is_not_carried_past_its_span(omega):
    """A window that sees a fraction of a slow wave cannot tell it from a ramp that goes on
    turning: the forecast moves from the present input by at most what the window spanned
    (carried on as identified, up to six times as far)."""
    worst = 0.0
    for phase in np.linspace(0, 2 * np.pi, 13):
        forecast = IdentifiedForecast(np.array(STEPS), WINDOW, (1.0,) * 6)
        forecast.reset(np.zeros(6))
        seen = []
        for k in range(int(4.0 / FRAME_DT)):
            u = np.full(6, np.sin(omega * k * FRAME_DT + phase))
            forecast.push(u)
            seen.append(u[3])
        window = seen[-int(3.0 / FRAME_DT) - 1:]
        span = max(window) - min(window)
        worst = max(worst, np.abs(forecast.forecast()[:, 3] - u[3]).max() / span)
    assert worst <= 1.0 + 1e-9
