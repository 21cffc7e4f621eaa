"""Classical and optimal washouts: stability, return to neutral, tilt, signs, W(s)."""

import math

import control
import numpy as np
import pytest

from pipeline.cueing.washouts import base as layout
from pipeline.cueing.washouts.base import CHANNELS
from pipeline.cueing.washouts.classical import ClassicalParams, ClassicalWashout
from pipeline.cueing.washouts.optimal import OptimalWashout

DT = 1 / 60
G0 = 9.80665


@pytest.fixture(scope="module")
def optimal():
    return OptimalWashout()


def _step(washout, axis, amplitude=1.0, seconds=90.0, pulse=None):
    system = washout.system(DT)
    n = int(seconds / DT)
    u = np.zeros((n, 6))
    end = n if pulse is None else 60 + int(pulse / DT)
    u[60:end, axis] = amplitude
    return system.run(u)


def test_classical_head_returns_to_neutral_after_a_step():
    """A sustained 1 m/s² surge: the head moves, then comes back within a millimetre, while
    the tilt settles at K·f/g."""
    y = _step(ClassicalWashout(), 0)
    assert np.abs(y[:, 0]).max() > 0.1
    assert abs(y[-1, 0]) < 1e-3 and abs(y[-1, 3]) < 1e-3
    assert y[-1, 16] == pytest.approx(0.6 / G0, rel=1e-3)


def test_classical_rotation_returns_to_neutral():
    y = _step(ClassicalWashout(), 4, amplitude=0.1)
    assert np.abs(y[:, layout.ATTITUDE][:, 1]).max() > 0.01
    assert abs(y[-1, 10]) < 1e-4


def test_classical_onset_has_the_aircraft_sign():
    """Positive surge, sway, heave inputs start positive accelerations; roll-right rate
    starts a roll-right attitude."""
    for axis in range(3):
        y = _step(ClassicalWashout(), axis, seconds=3)
        assert y[70, 6 + axis] > 0
    y = _step(ClassicalWashout(), 3, seconds=3, amplitude=0.1)
    assert y[90, 9] > 0 and y[90, 12] > 0


def test_classical_sway_tilt_sign():
    """Specific force to the right (+f_y) is rendered by rolling left (gravity to the right)."""
    y = _step(ClassicalWashout(ClassicalParams()), 1)
    assert y[-1, 15] == pytest.approx(-0.6 / G0, rel=1e-3)


@pytest.mark.parametrize("channel", CHANNELS)
def test_every_lqr_closed_loop_is_stable(optimal, channel):
    for design in optimal.designs[channel]:
        assert np.all(design.poles.real < 0)
        assert np.all(np.linalg.eigvals(design.a).real < 0)


def test_optimal_surge_step_is_rendered_by_tilt(optimal):
    """1 m/s² sustained surge: a tilt of a few degrees renders part of it, the head comes
    back to neutral, and the washout's own tilt rate exceeds 3°/s (the coordinator limits it)."""
    y = _step(optimal, 0)
    tilt = y[:, 16]
    assert 3.0 < math.degrees(tilt.max()) < 6.0
    assert math.degrees(np.abs(np.diff(tilt)).max() / DT) > 3.0
    assert abs(y[-1, 0]) < 1e-3 and np.abs(y[:, 0]).max() < 0.5


def test_optimal_onset_signs(optimal):
    for axis in range(3):
        y = _step(optimal, axis, seconds=3)
        assert y[62, 6 + axis] > 0
    y = _step(optimal, 4, seconds=3, amplitude=0.1)
    assert y[90, 13] > 0


def test_transfer_matrix_matches_the_state_space(optimal):
    """W_ij as polynomial ratios has the frequency response of the realised filter."""
    design = optimal.designs["surge-pitch"][1]
    ss = control.ss(design.a, design.b, design.c_u, design.d_u)
    w = optimal.transfer_matrix("surge-pitch")
    assert len(w) == 2 and len(w[0]) == 2
    for omega in (0.1, 1.0, 10.0):
        expected = ss(1j * omega)
        num, den = w[1][1]
        assert np.polyval(num, 1j * omega) / np.polyval(den, 1j * omega) == pytest.approx(
            expected[1, 1], rel=1e-5, abs=1e-9)
        assert den[0] == 1.0
