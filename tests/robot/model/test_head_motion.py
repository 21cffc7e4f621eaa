"""The head's motion from axis positions: known motions of the track and of one joint give
the specific force and body rates a pilot on them would feel."""

import math

import numpy as np
import pytest

from aircraft.units import G0
from robot.cell import load_cell
from robot.model.head_motion import head_motion
from robot.model.kinematics import RobotModel

DT = 0.004


@pytest.fixture(scope="module")
def model():
    return RobotModel(load_cell())


def test_at_rest_the_pilot_feels_one_g_and_no_rotation(model):
    t = np.arange(50) * DT
    motion = head_motion(model, t, np.tile(model.cell.neutral, (50, 1)))
    assert np.allclose(motion.specific_force, (0.0, 0.0, -G0), atol=1e-9)
    assert np.allclose(motion.body_rates, 0.0, atol=1e-12)
    assert np.allclose(motion.attitude, 0.0, atol=1e-12)
    assert np.allclose(motion.displacement, 0.0, atol=1e-12)


def test_the_track_alone_gives_surge_and_nothing_else(model):
    """The carriage sways along the track (cell x, the pilot's forward): the pilot feels
    −Aω² sin ωt forward and stays level."""
    amplitude, omega = 0.1, 2.0
    t = np.arange(1500) * DT
    q = np.tile(model.cell.neutral, (len(t), 1))
    q[:, 0] += amplitude * np.sin(omega * t)
    motion = head_motion(model, t, q)
    expected = -amplitude * omega**2 * np.sin(omega * motion.t)
    assert np.abs(motion.specific_force[:, 0] - expected).max() < 1e-5
    assert np.allclose(motion.specific_force[:, 1:], (0.0, -G0), atol=1e-6)
    assert np.allclose(motion.body_rates, 0.0, atol=1e-12)
    assert np.allclose(motion.displacement[:, 0], amplitude * np.sin(omega * motion.t))


def test_a_turning_base_is_felt_as_yaw_at_its_rate(model):
    """Axis 1 turns the whole arm about the vertical: the pilot yaws at that rate (sign by
    the aircraft's convention: positive is nose right, clockwise seen from above, so the
    counter-clockwise joint gives negative yaw rate) and feels the centripetal force."""
    rate = math.radians(10.0)
    t = np.arange(200) * DT
    q = np.tile(model.cell.neutral, (len(t), 1))
    q[:, 1] += rate * t
    motion = head_motion(model, t, q)
    assert np.allclose(motion.body_rates[:, :2], 0.0, atol=1e-9)
    assert np.allclose(motion.body_rates[:, 2], -rate, rtol=1e-6)
    assert np.allclose(motion.attitude[:, 2], -rate * motion.t, rtol=1e-6, atol=1e-9)
    lateral = np.hypot(motion.specific_force[:, 0], motion.specific_force[:, 1])
    assert lateral == pytest.approx(rate**2 * _axis1_radius(model), rel=1e-3)
    # Toward the axis, which turns with the pilot: a constant direction in the pilot's axes.
    assert np.ptp(motion.specific_force[:, 0]) < 1e-5 and np.ptp(motion.specific_force[:, 1]) < 1e-5


def _axis1_radius(model) -> float:
    """The head's distance from axis 1 (the vertical through the robot base): a quarter turn
    moves it along a chord of √2 radii."""
    q = model.cell.neutral.copy()
    a = model.pose(q, "head")[:3, 3]
    q[1] += math.pi / 2
    b = model.pose(q, "head")[:3, 3]
    return float(np.linalg.norm(a[:2] - b[:2]) / math.sqrt(2))


def test_too_few_positions_are_refused(model):
    with pytest.raises(ValueError):
        head_motion(model, np.arange(2) * DT, np.tile(model.cell.neutral, (2, 1)))
