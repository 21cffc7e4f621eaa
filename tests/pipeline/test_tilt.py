"""Tilt coordination: the rate never exceeds its limit, the target is reached."""

import math

import numpy as np
import pytest

from pipeline.tilt import TiltCoordinator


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
