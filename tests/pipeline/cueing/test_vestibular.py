"""The vestibular model: steady-state gains, corner frequencies, mid-band canal gain."""

import numpy as np
import pytest
from scipy.signal import freqs

from pipeline.cueing.vestibular import (
    DEFAULT_VESTIBULAR,
    CanalParams,
    OtolithParams,
    VestibularModel,
    VestibularParams,
)


def test_otolith_steady_state_gain_is_04():
    num, den = OtolithParams().transfer_function()
    assert np.polyval(num, 0) / np.polyval(den, 0) == pytest.approx(0.4)


def test_otolith_corners():
    """Zero at 1/τ_L = 0.1 rad/s, poles at 1/τ_1 = 0.2 and 1/τ_2 = 62.5 rad/s."""
    num, den = OtolithParams().transfer_function()
    assert np.roots(num) == pytest.approx([-0.1])
    assert sorted(np.roots(den).real) == pytest.approx([-62.5, -0.2])


def test_canal_corners_and_washout():
    """Double zero at 0 and one at -1/τ_L; poles -1/τ_a, -1/τ_1, -1/τ_2: no steady response."""
    num, den = CanalParams().transfer_function()
    assert sorted(np.roots(num).real) == pytest.approx([-1 / 0.06, 0.0, 0.0], abs=1e-6)
    assert sorted(np.roots(den).real) == pytest.approx([-200.0, -1 / 5.73, -1 / 80.0])
    assert np.polyval(num, 0) == 0.0


def test_canal_mid_band_gain():
    """Between the corners the sensed output is k times the rate: 0.5·(deg/s) for k = 28.65."""
    num, den = CanalParams().transfer_function()
    _, h = freqs(num, den, worN=[2.0])
    assert abs(h[0]) == pytest.approx(28.6479, rel=0.05)


def test_discrete_model_keeps_the_gains():
    model = VestibularModel(VestibularParams(), 1 / 60)
    gain = model.system.dc_gain()
    assert np.diag(gain)[:3] == pytest.approx([0.4, 0.4, 0.4], rel=1e-9)
    assert np.abs(np.diag(gain)[3:]).max() < 1e-9
    assert np.abs(gain - np.diag(np.diag(gain))).max() < 1e-12


def test_thresholds():
    assert VestibularParams().thresholds == pytest.approx([0.17, 0.17, 0.28, 2.0, 2.0, 1.6])


@pytest.mark.parametrize("pilots", [1, 2, 3])
def test_pilots_side_by_side_each_sense_as_one_alone(pilots):
    """``pilots`` copies of the model, fed side by side (from rest, or from the steady state
    of a first input), each give what one model alone gives on its part of the input,
    streaming or in one batch."""
    rng = np.random.default_rng(pilots)
    u = rng.normal(0, 1, size=(300, 6 * pilots))
    u0 = rng.normal(0, 1, 6 * pilots)
    together = VestibularModel(DEFAULT_VESTIBULAR, 1 / 60, pilots=pilots)
    assert together.params is DEFAULT_VESTIBULAR
    together.reset(u0)
    streamed = np.array([together.step(x) for x in u])
    batch_model = VestibularModel(DEFAULT_VESTIBULAR, 1 / 60, pilots=pilots)
    batch_model.reset(u0)
    batch = batch_model.run(u)
    assert streamed.shape == batch.shape == (300, 6 * pilots)
    assert np.abs(streamed - batch).max() < 1e-9
    for k in range(pilots):
        alone = VestibularModel(DEFAULT_VESTIBULAR, 1 / 60)
        alone.reset(u0[6 * k:6 * k + 6])
        part = slice(6 * k, 6 * k + 6)
        assert np.abs(alone.run(u[:, part]) - streamed[:, part]).max() < 1e-9
    rest = VestibularModel(DEFAULT_VESTIBULAR, 1 / 60, pilots=pilots)
    rest.reset()
    assert np.abs(rest.run(np.zeros((10, 6 * pilots)))).max() == 0.0
    steady = VestibularModel(DEFAULT_VESTIBULAR, 1 / 60, pilots=pilots)
    steady.reset(u0)
    held = steady.run(np.tile(u0, (50, 1)))
    assert np.abs(held - held[0]).max() < 1e-9 and np.abs(held[0]).max() > 0


def test_the_sensed_signals_do_not_depend_on_the_frame_rate():
    """A sharp roll input (a 0.3 s rate pulse, the kind a tilt corner or a gust makes),
    linear between 60 Hz frames: the model at 60 Hz senses what it senses at 960 Hz on the
    same input interpolated, to within 1e-6 of its peak; held over each frame instead (a
    zero-order hold), the 200 rad/s canal pole would turn each step into a spike."""
    frame = 1 / 60
    t = np.arange(0, 6, frame)
    p = np.where((t > 1.0) & (t < 1.3), 0.3, 0.0) + 0.05 * np.sin(2.0 * t)
    u = np.zeros((len(t), 6))
    u[:, 2] = 9.80665
    u[:, 3] = p

    def sensed(dt, inputs):
        model = VestibularModel(DEFAULT_VESTIBULAR, dt)
        model.reset(inputs[0])
        return model.run(inputs)

    coarse = sensed(frame, u)
    fine_t = np.arange(0, t[-1] + 1e-9, frame / 16)
    fine_u = np.column_stack([np.interp(fine_t, t, u[:, k]) for k in range(6)])
    fine = sensed(frame / 16, fine_u)[::16]
    assert np.abs(coarse[:, 3] - fine[:, 3]).max() < 1e-6 * np.abs(fine[:, 3]).max()
    held = np.repeat(u, 16, axis=0)[: len(fine_u)]
    staircase = sensed(frame / 16, held)[::16]
    assert np.abs(staircase[:, 3]).max() > 1.5 * np.abs(fine[:, 3]).max()
