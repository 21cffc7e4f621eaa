"""Discrete LTI systems: streaming and batch agree; steady-state starts do not move."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pipeline.cueing.lti import DiscreteLTI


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


@given(seed=st.integers(0, 2**31 - 1), order=st.integers(1, 6), inputs=st.integers(1, 3),
       outputs=st.integers(1, 3), frames=st.integers(1, 400), warm=st.booleans())
@settings(max_examples=80, deadline=None)
def test_streaming_and_batch_equal_scipy_dlsim_for_any_stable_system(seed, order, inputs,
                                                                    outputs, frames, warm):
    """Any stable continuous system, discretised and run over any input from rest or from a
    steady state: step by step and in one batch, both give what scipy's own discrete
    simulation gives (an independent reference), and leave the same state."""
    from scipy.signal import cont2discrete, dlsim

    rng = np.random.default_rng(seed)
    # A stable A: poles with negative real parts, mixed by a random well-conditioned basis.
    poles = -rng.uniform(0.1, 20.0, order)
    basis = np.linalg.qr(rng.normal(size=(order, order)))[0]
    a = basis @ np.diag(poles) @ basis.T + np.triu(rng.normal(0, 0.5, (order, order)), 1)
    a = basis @ np.diag(poles) @ basis.T if np.max(np.linalg.eigvals(a).real) >= 0 else a
    b, c = rng.normal(size=(order, inputs)), rng.normal(size=(outputs, order))
    d = rng.normal(size=(outputs, inputs))
    dt = 1 / 60
    u = rng.normal(size=(frames, inputs)) * rng.choice([0.01, 1.0, 100.0])
    one, two = (DiscreteLTI.from_continuous(a, b, c, d, dt) for _ in range(2))
    u0 = rng.normal(size=inputs) if warm else None
    one.reset(u0)
    two.reset(u0)
    x0 = one.x.copy()
    streamed = np.array([one.step(x) for x in u])
    batch = two.run(u)
    ad, bd, cd, dd, _ = cont2discrete((a, b, c, d), dt, method="zoh")
    _, reference, states = dlsim((ad, bd, cd, dd, dt), u, x0=x0)
    reference = reference.reshape(frames, outputs)
    scale = 1.0 + np.abs(reference).max()
    assert np.abs(streamed - reference).max() <= 1e-9 * scale
    assert np.abs(batch - reference).max() <= 1e-9 * scale
    assert np.array_equal(one.x, two.x)
