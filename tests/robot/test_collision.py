"""The collision filter: nothing that collides or comes inside the margin is passed on."""

import math

import numpy as np
import pytest

from robot.cell import load_cell
from robot.collision import CollisionFilter
from robot.model import RobotModel


@pytest.fixture(scope="module")
def setup():
    cell = load_cell()
    model = RobotModel(cell)
    return cell, model, CollisionFilter(model)


def test_neutral_keeps_the_margin(setup):
    cell, _, filt = setup
    assert filt.clearance(cell.neutral).distance >= filt.margin


@pytest.mark.parametrize("joint, angle, pair", [
    (2, 80.0, "floor"),      # reaching down puts the forearm into the floor
    (5, -90.0, "cabin"),     # folding the wrist back swings the cabin into the upper arm
    (1, -90.0, "wall"),      # turning right takes the cabin into the wall
])
def test_known_collisions_are_found(setup, joint, angle, pair):
    cell, _, filt = setup
    q = cell.neutral.copy()
    q[joint] = math.radians(angle)
    if joint == 2:
        q[3] = math.radians(30.0)
    clearance = filt.clearance(q)
    assert clearance.distance < filt.margin and pair in clearance.pair


def test_filter_holds_or_scales_back_and_records_the_event(setup):
    cell, _, filt = setup
    filt.reset(cell.neutral)
    q = cell.neutral.copy()
    q[2], q[3] = math.radians(80.0), math.radians(30.0)
    result = filt.filter(q)
    assert filt.clearance(result).distance >= filt.margin
    assert not np.allclose(result, q)
    event = filt.events[-1]
    assert "floor" in event.pair and 0.0 <= event.fraction < 1.0


def test_non_finite_candidate_is_held(setup):
    cell, _, filt = setup
    filt.reset(cell.neutral)
    result = filt.filter(np.full(7, math.nan))
    assert np.array_equal(result, cell.neutral)
    assert filt.events[-1].pair == ("input", "non-finite")


def test_random_walk_never_passes_an_unsafe_configuration(setup):
    """A random walk of candidates, some far into obstacles: every output keeps the margin."""
    cell, _, filt = setup
    filt.reset(cell.neutral)
    rng = np.random.default_rng(9)
    q = cell.neutral.copy()
    refused = 0
    for _ in range(150):
        candidate = np.clip(q + rng.normal(0, 0.15, 7), cell.lower, cell.upper)
        q = filt.filter(candidate)
        refused += not np.array_equal(q, candidate)
        assert filt.clearance(q).distance >= filt.margin
    assert refused > 0
