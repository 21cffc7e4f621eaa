"""The clearance anchor vouches only for configurations that really keep the margin."""

import numpy as np
import pytest

from robot.cell import load_cell
from robot.clearance_anchor import ClearanceAnchor, chain_levers
from robot.collision import CollisionFilter
from robot.model import RobotModel


@pytest.fixture(scope="module")
def parts():
    model = RobotModel(load_cell())
    collision = CollisionFilter(model)
    return model, collision, ClearanceAnchor(collision, chain_levers(model))


def test_certified_configurations_keep_the_margin_and_the_extra(parts):
    model, collision, anchor = parts
    cell = model.cell
    rng = np.random.default_rng(7)
    extra, certified = 0.05, 0
    for _ in range(150):
        centre = np.clip(cell.neutral + rng.uniform(-0.3, 0.3, 7), cell.lower, cell.upper)
        anchor.measure(centre)
        half = rng.uniform(0.0, 0.03, 7)
        q = np.clip(centre + rng.uniform(-1, 1, 7) * half, cell.lower, cell.upper)
        if anchor.certifies(half, extra):
            certified += 1
            assert collision.clearance(q).distance >= collision.margin + extra
    assert certified > 20  # the bound is not so loose that it never vouches


def test_a_cabin_link_distance_depends_only_on_the_axes_after_its_carrier(parts):
    model, collision, _ = parts
    q = model.cell.neutral.copy()
    _, before = collision.distances(q)
    for pair, carrier in enumerate(CollisionFilter.SELF_CARRIERS):
        moved = q.copy()
        moved[: carrier + 1] += 0.2  # the track and every joint up to the carrier
        _, after = collision.distances(moved)
        assert after[pair].distance == pytest.approx(before[pair].distance, abs=1e-6)


def test_cover_measures_only_when_the_anchor_cannot_vouch(parts):
    model, _, anchor = parts
    anchor.clear()
    q = model.cell.neutral
    box = np.vstack((q - 0.001, q + 0.001))
    before = anchor.measurements
    assert anchor.cover(box, 0.05)
    assert anchor.cover(box + 0.002, 0.05)
    assert anchor.measurements == before + 1
    # A box far larger than the room needs a new anchor and still cannot be vouched for.
    assert not anchor.cover(np.vstack((q - 0.5, q + 0.5)), 0.05)
    assert anchor.measurements == before + 2
