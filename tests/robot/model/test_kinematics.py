"""The Pinocchio model agrees with the DH chain; the reference poses of the robot."""

import numpy as np
import pytest

from robot.cell import load_cell
from robot.model.kinematics import RobotModel, dh_flange


@pytest.fixture(scope="module")
def cell():
    return load_cell()


@pytest.fixture(scope="module")
def model(cell):
    return RobotModel(cell)


def test_flange_at_zero(cell, model):
    """q = 0 (carriage at neutral): flange at (1716, 0, 2020) mm, its z axis along base +x."""
    pose = model.pose(np.array([cell.track_neutral, 0, 0, 0, 0, 0, 0]), "flange")
    assert pose[:3, 3] * 1000 == pytest.approx([1716.0, 0.0, 2020.0], abs=1e-9)
    assert pose[:3, 2] == pytest.approx([1.0, 0.0, 0.0], abs=1e-12)


def test_fk_matches_the_dh_chain(cell, model):
    """At 200 random configurations the Pinocchio flange pose equals the DH product (1e-9)."""
    rng = np.random.default_rng(7)
    for _ in range(200):
        q = rng.uniform(cell.lower, cell.upper)
        assert np.abs(model.pose(q, "flange") - dh_flange(cell, q)).max() < 1e-9


def test_track_moves_everything_along_x(cell, model):
    q = cell.neutral.copy()
    before = model.poses(q)
    q[0] += 0.25
    after = model.poses(q)
    for name in before:
        assert after[name][:3, 3] - before[name][:3, 3] == pytest.approx([0.25, 0, 0], abs=1e-12)


def test_cabin_is_level_at_neutral(cell, model):
    assert model.pose(cell.neutral, "cabin")[:3, :3] == pytest.approx(np.eye(3), abs=1e-9)


def test_jacobian_matches_finite_differences(cell, model):
    q = cell.neutral + 0.1
    jac = model.jacobian(q, "head")
    h = 1e-7
    for k in range(7):
        dq = np.zeros(7)
        dq[k] = h
        moved = (model.pose(q + dq)[:3, 3] - model.pose(q)[:3, 3]) / h
        assert moved == pytest.approx(jac[:3, k], abs=1e-5)
