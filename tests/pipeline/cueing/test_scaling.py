"""Polynomial scaling: the thesis's coefficients, end values and slopes, symmetry, limits."""

import numpy as np
import pytest

from pipeline.cueing.scaling import AxisScaling, PolynomialScaling
from pipeline.errors import CueingConfigError

X = PolynomialScaling(6.0, 6.0, 1.0, 0.1)
Y = PolynomialScaling(6.0, 0.8, 0.2, 0.1)
ROT = PolynomialScaling(3.14, 1.57, 0.785, 0.1)


def test_worked_coefficients():
    """The scaling polynomial's worked example: X gives p2 = 0.15, p3 = -0.025; Y/Z give
    p2 = -0.016667, p3 = 0.000926."""
    assert X.coefficients == pytest.approx((0.0, 1.0, 0.15, -0.025))
    assert Y.coefficients == pytest.approx((0.0, 0.2, -0.016667, 0.000926), abs=1e-6)


@pytest.mark.parametrize("axis", [X, Y, ROT])
def test_end_values_and_slopes(axis):
    """P(0) = 0, P(x_amax) = x_zmax, P'(0) = s0, P'(x_amax) = s1."""
    h = 1e-6
    assert axis.apply(0.0) == 0.0
    assert axis.apply(axis.x_amax) == pytest.approx(axis.x_zmax)
    assert (axis.apply(h) - axis.apply(0.0)) / h == pytest.approx(axis.s0, rel=1e-4)
    a = axis.x_amax
    assert (axis.apply(a) - axis.apply(a - h)) / h == pytest.approx(axis.s1, rel=1e-3)


def test_odd_symmetric_and_limited():
    x = np.linspace(-12, 12, 241)
    assert X.apply(-x) == pytest.approx(-X.apply(x))
    assert X.apply(-6.0) == pytest.approx(-6.0)
    assert X.apply(np.array([7.0, 100.0, -50.0])) == pytest.approx([6.0, 6.0, -6.0])


def test_monotonic_on_the_range():
    x = np.linspace(0, 6, 601)
    for axis in (X, Y, ROT):
        assert np.all(np.diff(axis.apply(x * axis.x_amax / 6)) > 0)


def test_non_monotonic_parameters_are_rejected():
    """A steep start that must bend back to reach x_zmax folds the output: rejected."""
    with pytest.raises(CueingConfigError, match="not increasing"):
        PolynomialScaling(6.0, 0.8, 1.0, 0.1)


def test_axis_scaling_matches_each_axis():
    scaling = AxisScaling((X, Y, Y, ROT, ROT, ROT))
    u = np.random.default_rng(1).normal(0, 3, size=(50, 6))
    out = scaling.apply(u)
    for k, axis in enumerate((X, Y, Y, ROT, ROT, ROT)):
        assert out[:, k] == pytest.approx(axis.apply(u[:, k]), rel=1e-12, abs=1e-15)


def test_no_shipped_axis_amplifies_mid_range_inputs():
    """Every shipped axis scales small inputs the most: its slope never rises above s0 (the
    thesis's surge axis, x_zmax = x_amax = 6 with s0 = 1, reached 1.3 at 2 m/s²), and the
    measure itself sees such a rise."""
    from pipeline.cueing.config import load_config

    for axis in load_config().scaling.axes:
        assert axis.largest_slope <= axis.s0 + 1e-12
    assert PolynomialScaling(6.0, 6.0, 1.0, 0.1).largest_slope == pytest.approx(1.3)
