"""The head's specific force and angular velocity from one state: at rest, against the
finite differences of a series of positions (the delivered-motion measure), and their
Jacobians against central differences."""

import numpy as np
import pytest

from aircraft.units import G0
from robot.cell import load_cell
from robot.model.head_motion import head_motion
from robot.model.head_sensing import HeadSensingModel
from robot.model.kinematics import RobotModel


@pytest.fixture(scope="module")
def model():
    return RobotModel(load_cell())


def test_at_rest_the_head_senses_one_g_down_and_no_rotation(model):
    sensing = HeadSensingModel(model)
    zero = np.zeros(7)
    f, omega = sensing.at(model.cell.neutral, zero, zero)
    assert f == pytest.approx((0.0, 0.0, -G0), abs=1e-12)
    assert omega == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)


def test_it_agrees_with_the_motion_measured_from_positions(model):
    """Every axis on a smooth sinusoid (0.1 m or rad, 2 to 5 rad/s) sampled every 1 ms: the
    specific force and body rates of the state equal those :func:`head_motion` differences
    out of the positions, to the differencing error."""
    sensing = HeadSensingModel(model)
    t = np.arange(0.0, 1.0, 1e-3)
    omega = np.linspace(2.0, 5.0, 7)
    q = model.cell.neutral + 0.1 * np.sin(np.outer(t, omega))
    v = 0.1 * omega * np.cos(np.outer(t, omega))
    a = -0.1 * omega**2 * np.sin(np.outer(t, omega))
    measured = head_motion(model, t, q)
    for k in range(1, len(t) - 1, 97):
        f, w = sensing.at(q[k], v[k], a[k])
        assert f == pytest.approx(measured.specific_force[k - 1], abs=2e-3)
        assert w == pytest.approx(measured.body_rates[k - 1], abs=2e-5)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_its_jacobians_are_the_derivatives(model, seed):
    """At a random state around neutral, each Jacobian equals the central difference of
    :meth:`HeadSensingModel.at` (step 1e-6) to 1e-7, and the linearised values equal the
    plain ones."""
    sensing = HeadSensingModel(model)
    rng = np.random.default_rng(seed)
    q = model.cell.neutral + rng.uniform(-0.3, 0.3, 7)
    v, a = rng.uniform(-0.8, 0.8, 7), rng.uniform(-2.0, 2.0, 7)
    linear = sensing.linearised(q, v, a)
    f, w = sensing.at(q, v, a)
    assert np.allclose(linear.f, f, atol=1e-12) and np.allclose(linear.omega, w, atol=1e-12)
    step = 1e-6
    for which, (df, dw) in enumerate(((linear.df_dq, linear.domega_dq),
                                      (linear.df_dv, linear.domega_dv),
                                      (linear.df_da, np.zeros((3, 7))))):
        for k in range(7):
            state = [q.copy(), v.copy(), a.copy()]
            state[which][k] += step
            f_plus, w_plus = sensing.at(*state)
            state[which][k] -= 2 * step
            f_minus, w_minus = sensing.at(*state)
            assert df[:, k] == pytest.approx((f_plus - f_minus) / (2 * step), abs=1e-7)
            assert dw[:, k] == pytest.approx((w_plus - w_minus) / (2 * step), abs=1e-7)
