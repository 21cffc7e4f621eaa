"""Discrete LTI systems: streaming and batch agree; steady-state starts do not move."""

import numpy as np
import pytest

from pipeline.lti import DiscreteLTI


def _system():
    a = np.array([[0.0, 1.0], [-4.0, -1.0]])
    b = np.array([[0.0], [4.0]])
    c = np.array([[1.0, 0.0], [0.0, 1.0]])
    d = np.array([[0.0], [0.5]])
    return DiscreteLTI.from_continuous(a, b, c, d, 1 / 60)


def test_step_and_run_agree():
    u = np.sin(np.linspace(0, 20, 500))[:, None]
    one, two = _system(), _system()
    streamed = np.array([one.step(x) for x in u])
    batch = two.run(u)
    assert np.abs(streamed - batch).max() < 1e-12
    assert np.abs(one.x - two.x).max() < 1e-12


def test_steady_state_start():
    sys = _system()
    sys.reset(np.array([2.0]))
    y = sys.run(np.full((100, 1), 2.0))
    assert np.abs(y - y[0]).max() < 1e-12
    assert y[0, 0] == pytest.approx(2.0)
