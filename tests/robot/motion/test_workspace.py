"""Workspace tools: the largest rectangle, the head envelope, the neutral recommendation."""

import json
import math

import numpy as np
import pytest

from robot.cell import load_cell
from robot.model.kinematics import RobotModel
from robot.motion.workspace import (
    WristSpace,
    envelope_score,
    free_wrist_ranges,
    head_envelope,
    largest_rectangle,
    recommend_neutral,
)
from tests.pipeline.cli.runner import robocue

BUDGET = np.array([0.5, 0.4, 0.3, math.radians(15), math.radians(15), math.radians(20)])


@pytest.fixture(scope="module")
def model():
    return RobotModel(load_cell())


def test_largest_rectangle():
    mask = np.array([[1, 1, 0, 1],
                     [1, 1, 1, 1],
                     [0, 1, 1, 1]], dtype=bool)
    rows, cols = largest_rectangle(mask)
    assert (rows.start, rows.stop, cols.start, cols.stop) == (1, 3, 1, 4)
    assert largest_rectangle(np.zeros((3, 3), dtype=bool)) is None
    assert largest_rectangle(np.ones((2, 5), dtype=bool)) == (slice(0, 2), slice(0, 5))


def test_wrist_ranges_are_those_free_for_every_q2_q3_near_neutral():
    """q2/q3 outside the window may collide anywhere; inside it one q2/q3 cell blocks q4
    index 3: the ranges are q4 indices 0-2 across every q5, in radians."""
    grid = np.radians(np.arange(0.0, 50.0, 10.0))  # 0..40 deg, 5 values
    free = np.ones((5, 5, 5, 5), dtype=bool)
    free[4, :, :, :] = False  # q2 = 40 deg: outside a 15 deg window around 10 deg
    free[1, 2, 3:, :] = False  # q2 = 10, q3 = 20 deg: inside
    neutral = np.array([0.0, 0.0, *np.radians((10.0, 10.0)), 0.0, 0.0, 0.0])
    ranges = free_wrist_ranges(WristSpace(grid, grid, grid, grid, free), neutral,
                               math.radians(15.0))
    assert ranges.everywhere[:3].all() and not ranges.everywhere[3:].any()
    assert ranges.q4 == (0.0, pytest.approx(math.radians(20.0)))
    assert ranges.q5 == (0.0, pytest.approx(math.radians(40.0)))
    free[1, 1, :, :] = False
    assert free_wrist_ranges(WristSpace(grid, grid, grid, grid, free), neutral,
                             math.radians(15.0)).block is None


def test_head_envelope_covers_the_cueing_budget(model):
    """From the shipped neutral pose the head reaches at least the shipped cueing budget in
    every direction, and each reach is really reachable (IK inside limits, collision free)."""
    from pipeline.cueing.config import load_config

    budget = load_config().budget
    shipped = np.array([*budget.displacement, *budget.rotation])
    envelope = head_envelope(model, model.cell.neutral, steps=8)
    assert envelope_score(envelope, shipped) >= 1.0
    assert np.all(envelope.minus > 0) and np.all(envelope.plus > 0)


def test_recommended_neutral_is_no_worse(model):
    neutral, envelope, score = recommend_neutral(model, BUDGET, steps=6)
    current = envelope_score(head_envelope(model, model.cell.neutral, steps=6), BUDGET)
    assert score >= current - 1e-9
    assert np.all(neutral >= model.cell.lower) and np.all(neutral <= model.cell.upper)


def test_workspace_command(tmp_path):
    proc = robocue("workspace", "--step", "30", "--json", "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    report = json.loads(proc.stdout)
    assert set(report["envelope"]) == {"x", "y", "z", "roll", "pitch", "yaw"}
    assert 0.0 < report["wrist_free_fraction"] < 1.0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["head-envelope.png", "wrist-space.png"]
