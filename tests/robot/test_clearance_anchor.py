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


def _material_points(model):
    """Points of the moving collision shapes, each fixed in the body that carries it: on the
    five capsules (their ends and middles, a radius out along the carrier's axes), the cabin's
    corners and the pilot's sphere. Returns a function of q giving them in the cell frame."""
    import itertools

    import pinocchio as pin

    cell, geometry = model.cell, model.cell.collision
    m, d = model.model, model.data
    joints = [m.getJointId(f"joint_{k}") for k in range(1, 7)]
    carriers = [joints[k] for k in (0, 1, 2, 3, 5)]  # base, upper arm, elbow, forearm, wrist
    pin.framesForwardKinematics(m, d, cell.neutral)
    origins = [d.oMi[j].translation.copy() for j in joints]
    flange = d.oMf[model.frame_ids["flange"]].translation.copy()
    ends = [(origins[0] + 0.5 * d.oMi[joints[0]].rotation[:, 2], origins[1]),
            (origins[1], origins[2]), (origins[2], origins[3]), (origins[3], origins[4]),
            (origins[4], flange)]
    directions = [sign * axis for axis in np.eye(3) for sign in (-1.0, 1.0)]
    on_links = [(carrier, d.oMi[carrier].actInv(p) + radius * u)
                for (a, b), carrier, radius in zip(ends, carriers, geometry.link_radii, strict=True)
                for p in (a, b, (a + b) / 2) for u in directions]
    cabin = d.oMf[model.frame_ids["cabin"]]
    head = d.oMf[model.frame_ids["head"]].translation.copy()
    half, center = np.array(geometry.cabin_size) / 2, np.array(geometry.cabin_center)
    on_cabin = ([center + half * np.array(s) for s in itertools.product((-1.0, 1.0), repeat=3)]
                + [cabin.actInv(head + geometry.pilot_radius * u) for u in directions])

    def points(q):
        pin.framesForwardKinematics(m, d, q)
        placed = d.oMf[model.frame_ids["cabin"]]
        return np.array([d.oMi[carrier].act(p) for carrier, p in on_links]
                        + [placed.act(p) for p in on_cabin])
    return points


@pytest.mark.parametrize("axis", range(7))
def test_one_axis_moves_no_point_of_the_shapes_further_than_its_lever(parts, axis):
    """One axis at a time (where no other axis's motion can make up for a short lever), from
    random configurations and by random steps up to 0.02: no point of a capsule, the cabin
    or the pilot moves further than that axis's lever times the step."""
    model, _, _ = parts
    cell = model.cell
    lever = chain_levers(model)[axis]
    points = _material_points(model)
    rng = np.random.default_rng(60 + axis)
    for _ in range(250):
        q = rng.uniform(cell.lower, cell.upper)
        step = np.zeros(7)
        step[axis] = rng.choice((-1.0, 1.0)) * rng.uniform(1e-4, 0.02)
        moved = np.linalg.norm(points(q + step) - points(q), axis=1).max()
        assert moved <= lever * abs(step[axis]) + 1e-9, (q, step)


def _near_an_obstacle(collision, rng, distance):
    """A configuration whose closest pair is ``distance`` [m] apart: from near the neutral
    pose along a random direction of the axes until the distance falls to that (bisection),
    or None if that direction meets nothing."""
    cell = collision.model.cell
    start = np.clip(cell.neutral + rng.uniform(-0.2, 0.2, 7), cell.lower, cell.upper)
    if collision.clearance(start).distance <= distance:
        return None
    direction = rng.normal(0.0, 1.0, 7)
    direction /= np.linalg.norm(direction)
    lo, hi = 0.0, 3.0
    if collision.clearance(np.clip(start + hi * direction, cell.lower, cell.upper)).distance > distance:
        return None
    for _ in range(30):
        mid = (lo + hi) / 2
        q = np.clip(start + mid * direction, cell.lower, cell.upper)
        lo, hi = (mid, hi) if collision.clearance(q).distance > distance else (lo, mid)
    return np.clip(start + lo * direction, cell.lower, cell.upper)


@pytest.mark.parametrize("extra", [0.0, 0.05])
def test_near_an_obstacle_certified_configurations_keep_the_margin_and_the_extra(parts, extra):
    """Anchors 0.05 to 0.1 m from an obstacle (closer than the margin plus the extra, or just
    beyond): every configuration in a box the anchor certifies (its corners and points
    inside) keeps the margin plus the extra by the exact distance query."""
    model, collision, anchor = parts
    cell = model.cell
    rng = np.random.default_rng(11)
    certified = anchors = 0
    while anchors < 40:
        centre = _near_an_obstacle(collision, rng, rng.uniform(0.05 + extra, 0.1 + extra))
        if centre is None:
            continue
        anchors += 1
        anchor.measure(centre)
        for _ in range(20):
            half = rng.uniform(0.0, 0.004, 7)
            if not anchor.certifies(half, extra):
                continue
            certified += 1
            for _ in range(6):
                signs = rng.choice((-1.0, 1.0), 7) * rng.uniform(0.5, 1.0, 7)
                q = np.clip(centre + signs * half, cell.lower, cell.upper)
                assert collision.clearance(q).distance >= collision.margin + extra
    assert certified > 20
