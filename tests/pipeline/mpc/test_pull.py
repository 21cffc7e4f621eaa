"""The MPC's terminal cost: the value of bringing an axis back to neutral at rest optimally,
checked against that motion simulated."""

from dataclasses import replace

import numpy as np
import pytest

from pipeline.cueing.config import load_config
from pipeline.mpc.pull import terminal_value, upper_factor

PARAMS = load_config().mpc


def _simulated_cost(params, x0, dt=1e-4, seconds=60.0):
    """The cost of the optimal feedback a = −(1/acceleration)·B'Px from x0, integrated."""
    p = terminal_value(params)
    gain = p[1] / params.acceleration
    x, cost = np.array(x0, float), 0.0
    for _ in range(int(seconds / dt)):
        a = -gain @ x
        cost += dt * (params.neutral * x[0] ** 2 + params.velocity * x[1] ** 2
                      + params.acceleration * a * a)
        x = x + dt * np.array((x[1], a))
    return cost


@pytest.mark.parametrize("neutral", [2.0, 0.1, 0.0])
def test_the_terminal_value_is_the_cost_of_the_optimal_return_to_neutral(neutral):
    params = replace(PARAMS, neutral=neutral)
    x0 = (0.0, 0.4) if neutral == 0.0 else (0.3, -0.2)
    p = terminal_value(params)
    assert np.array(x0) @ p @ np.array(x0) == pytest.approx(_simulated_cost(params, x0), rel=2e-3)


def test_the_upper_factor_reproduces_the_value():
    p = terminal_value(PARAMS)
    u = upper_factor(p)
    assert u[1, 0] == 0.0 and np.allclose(u.T @ u, p)
