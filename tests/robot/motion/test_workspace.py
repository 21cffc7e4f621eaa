"""Workspace tools: the largest rectangle, the head envelope, the neutral recommendation."""

import json
import math

import numpy as np
import pytest

from robot.cell import load_cell
from robot.model.kinematics import RobotModel
from robot.motion.workspace import envelope_score, head_envelope, largest_rectangle, recommend_neutral
from tests.pipeline.cli.test_flight import robocue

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


def test_head_envelope_covers_the_cueing_budget(model):
    """From the shipped neutral pose the head reaches at least the default cueing budget in
    every direction, and each reach is really reachable (IK inside limits, collision free)."""
    envelope = head_envelope(model, model.cell.neutral, steps=8)
    assert envelope_score(envelope, BUDGET) >= 1.0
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
