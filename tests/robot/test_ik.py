"""Inverse kinematics: round trips, warm starts, limits, unreachable and non-finite poses."""

import math

import numpy as np
import pytest

from robot.cell import load_cell
from robot.ik import HeadIK
from robot.model import RobotModel


@pytest.fixture(scope="module")
def setup():
    cell = load_cell()
    model = RobotModel(cell)
    return cell, model, HeadIK(model)


def _inside(cell, q):
    return np.all(q >= cell.lower - 1e-12) and np.all(q <= cell.upper + 1e-12)


def test_round_trip_from_neutral(setup):
    """1000 head poses around neutral (track ±0.3 m, joints ±14°), each solved from neutral:
    residual below 0.01 mm and 0.001°, inside the working limits."""
    cell, model, ik = setup
    rng = np.random.default_rng(11)
    for _ in range(1000):
        q = np.clip(cell.neutral + np.concatenate([[rng.uniform(-0.3, 0.3)],
                                                   rng.uniform(-0.25, 0.25, 6)]),
                    cell.lower, cell.upper)
        result = ik.solve(model.pose(q))
        assert result.reached
        assert result.position_error_mm < 0.01 and result.rotation_error_deg < 0.001
        assert _inside(cell, result.q)


def test_smooth_trajectory_warm_started(setup):
    """A head path of ±0.2 m surge, ±0.1 m heave and ±8° pitch, solved frame to frame from
    the previous solution: every frame reached in a few iterations, joints continuous."""
    cell, model, ik = setup
    neutral = model.pose(cell.neutral)
    q = cell.neutral.copy()
    previous = q
    for k in range(600):
        t = k / 60
        target = neutral.copy()
        target[0, 3] += 0.2 * math.sin(0.5 * t)
        target[2, 3] += 0.1 * math.sin(0.8 * t)
        pitch = math.radians(8) * math.sin(0.3 * t)
        c, s = math.cos(pitch), math.sin(pitch)
        target[:3, :3] = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]) @ neutral[:3, :3]
        result = ik.solve(target, q)
        assert result.reached and result.iterations <= 4 and _inside(cell, result.q)
        assert np.abs(result.q - previous).max() < 0.02
        previous = q = result.q


def test_track_takes_the_surge(setup):
    """A pure surge of the head is taken mostly by the track."""
    cell, model, ik = setup
    target = model.pose(cell.neutral)
    target[0, 3] += 0.3
    result = ik.solve(target)
    assert result.reached and result.q[0] - cell.neutral[0] > 0.2


def test_unreachable_pose_gives_the_closest_and_the_residual(setup):
    cell, model, ik = setup
    target = model.pose(cell.neutral)
    target[0, 3] += 5.0
    result = ik.solve(target)
    assert not result.reached and result.position_error_mm > 1000
    assert _inside(cell, result.q)
    assert np.linalg.norm(model.pose(result.q)[:3, 3] - target[:3, 3]) * 1000 == pytest.approx(
        result.position_error_mm, rel=1e-6)


def test_non_finite_pose_is_refused_safely(setup):
    cell, model, ik = setup
    target = model.pose(cell.neutral)
    target[1, 3] = math.nan
    result = ik.solve(target, cell.neutral)
    assert not result.reached and math.isinf(result.position_error_mm)
    assert np.array_equal(result.q, cell.neutral)


def test_wrist_singularity_is_crossed_without_blowing_up(setup):
    """A path that drives q5 through zero stays finite, inside the limits and continuous."""
    cell, model, ik = setup
    q = cell.neutral.copy()
    previous = q
    for k in range(200):
        goal = cell.neutral.copy()
        goal[5] = math.radians(45 - 90 * k / 199)
        result = ik.solve(model.pose(goal), q)
        assert np.isfinite(result.q).all() and _inside(cell, result.q)
        assert np.abs(result.q - previous).max() < 0.2
        previous = q = result.q


def test_round_trip_over_the_cueing_region(setup):
    """1000 head poses drawn in the cueing region around neutral (70 % of the default budget
    on every axis at once: ±0.35/0.28/0.21 m, ±10.5/10.5/14°), each solved from neutral:
    reached within 0.01 mm and 0.001°, inside the working limits."""
    from robot.cell import rpy_matrix

    cell, model, ik = setup
    base = model.pose(cell.neutral)
    budget = np.array([0.5, 0.4, 0.3, math.radians(15), math.radians(15), math.radians(20)])
    rng = np.random.default_rng(4)
    for _ in range(1000):
        d = rng.uniform(-1, 1, 6) * budget * 0.7
        target = base.copy()
        target[:3, 3] += d[:3]
        target[:3, :3] = rpy_matrix(*d[3:]) @ base[:3, :3]
        result = ik.solve(target)
        assert result.reached and _inside(cell, result.q)
        assert result.position_error_mm < 0.01 and result.rotation_error_deg < 0.001


def test_a_target_too_far_for_finite_arithmetic_is_not_reached(setup):
    """A target 1e305 m away: the start, not reached, an infinite residual (no exception)."""
    cell, _, ik = setup
    target = np.eye(4)
    target[0, 3] = 1e305
    result = ik.solve(target)
    assert not result.reached and result.position_error_mm == math.inf
    assert np.array_equal(result.q, cell.neutral)


def _residual(model, q, target):
    """Position [m] and rotation [rad] of the head at q from ``target`` (forward kinematics)."""
    pose = model.pose(q)
    relative = pose[:3, :3].T @ target[:3, :3]
    angle = math.acos(min(1.0, max(-1.0, (np.trace(relative) - 1) / 2)))
    return float(np.linalg.norm(pose[:3, 3] - target[:3, 3])), angle


def test_a_pose_just_beyond_reach_is_not_reached_and_a_reached_pose_is_exact(setup):
    """Toward a point far out in a random direction, head poses pushed out 3 mm at a time
    from the closest the arm and track get (in the orientation the head has there) until
    one is reported not reached: there is always one, 3 mm beyond a reached pose, and its
    residual is real; and every pose reported reached, out there or random ones inside the
    working limits, is within 0.01 mm and 0.001° by forward kinematics."""
    cell, model, ik = setup
    rng = np.random.default_rng(17)
    tolerance_m, tolerance_rad = 1e-5, math.radians(0.001)
    beyond = 0
    for _ in range(12):
        direction = rng.normal(0.0, 1.0, 3)
        direction /= np.linalg.norm(direction)
        far = model.pose(cell.neutral)
        far[:3, 3] += 4.0 * direction
        q = ik.solve(far).q
        for _ in range(100):
            target = model.pose(q)
            edge = target[:3, 3].copy()
            target[:3, 3] = edge + 0.003 * (far[:3, 3] - edge) / np.linalg.norm(far[:3, 3] - edge)
            result = ik.solve(target, q)
            position, rotation = _residual(model, result.q, target)
            if not result.reached:
                assert position > tolerance_m or rotation > tolerance_rad
                beyond += 1
                break
            assert position <= tolerance_m and rotation <= tolerance_rad
            q = result.q
    assert beyond == 12
    for _ in range(30):
        q = rng.uniform(cell.lower, cell.upper)
        target = model.pose(q)
        result = ik.solve(target, np.clip(q + rng.normal(0.0, 0.05, 7), cell.lower, cell.upper))
        position, rotation = _residual(model, result.q, target)
        assert result.reached == (position <= tolerance_m and rotation <= tolerance_rad)
