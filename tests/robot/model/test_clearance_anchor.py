"""The clearance anchor vouches only for configurations that really keep the margin."""

import numpy as np
import pytest

from robot.cell import load_cell
from robot.model.clearance_anchor import ClearanceAnchor, chain_levers
from robot.model.collision import CollisionFilter
from robot.model.kinematics import RobotModel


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


def _variant(cell, cabin_center=None, head=None):
    import dataclasses

    geometry = cell.collision
    if cabin_center is not None:
        geometry = dataclasses.replace(geometry, cabin_center=cabin_center)
    return dataclasses.replace(cell, collision=geometry,
                               head=cell.head if head is None else np.array(head))


@pytest.mark.parametrize("variant", ["shipped", "cabin below the flange", "head far out"])
def test_the_levers_are_the_chain_plus_the_farthest_point_of_cabin_and_pilot(parts, variant):
    """Per joint: the DH chain from that joint to the flange, plus the farthest cabin corner
    or pilot surface from the flange (measured here on the placed frames of the model), plus
    the thickest capsule; one per metre of track. Also for a cabin hung the other way (its
    farthest corner elsewhere) and a head far outside the cabin (the pilot the farthest)."""
    import itertools

    shipped = parts[0].cell
    cell = {"shipped": shipped,
            "cabin below the flange": _variant(shipped, cabin_center=(0.9, 0.0, -0.6)),
            "head far out": _variant(shipped, head=(2.5, -1.2, 0.4))}[variant]
    model = RobotModel(cell)
    geometry = cell.collision
    poses = model.poses(cell.neutral)
    flange = poses["flange"][:3, 3]
    cabin, head = poses["cabin"], poses["head"][:3, 3]
    half, centre = np.array(geometry.cabin_size) / 2, np.array(geometry.cabin_center)
    corners = [cabin[:3, :3] @ (centre + half * np.array(s)) + cabin[:3, 3]
               for s in itertools.product((-1.0, 1.0), repeat=3)]
    reach = max(max(np.linalg.norm(c - flange) for c in corners),
                np.linalg.norm(head - flange) + geometry.pilot_radius)
    links = [np.hypot(row.a, row.d) for row in cell.dh]
    expected = [1.0] + [sum(links[j:]) + reach + max(geometry.link_radii) for j in range(6)]
    assert chain_levers(model) == pytest.approx(expected, rel=1e-12)


def _rule(collision, levers, q, deviation, extra):
    """The certification rule as the module's docstring states it, evaluated apart: every
    pair keeps more than margin + extra after the distance its moving axes can eat."""
    room = collision.pair_distances(q) - collision.margin - collision.DISTANCE_TOLERANCE
    axes = np.arange(7)
    rows = [levers] + [np.where(axes > carrier, levers, 0.0)
                       for carrier in CollisionFilter.SELF_CARRIERS]
    return all(row @ deviation < r - extra for row, r in zip(rows, room, strict=True))


def test_certification_follows_the_rule_pair_by_pair_near_its_edge(parts):
    """Anchors all over the cell (near the floor, the track and the cabin's own links),
    deviations scaled to either side of where the rule flips: certifies agrees with the rule
    evaluated apart, each cabin-link pair counting only the axes after its carrier."""
    model, collision, _ = parts
    cell = model.cell
    levers = chain_levers(model)
    anchor = ClearanceAnchor(collision, levers)
    rng = np.random.default_rng(11)
    flips = 0
    for _ in range(120):
        q = cell.lower + (cell.upper - cell.lower) * rng.uniform(0.1, 0.9, 7)
        if not collision.keeps_margin(q):
            continue
        anchor.measure(q)
        direction = rng.uniform(0.0, 1.0, 7) * (rng.uniform(size=7) < 0.6)
        if not direction.any():
            continue
        for scale in (1e-4, 1e-3, 3e-3, 1e-2, 3e-2, 0.1):
            extra = rng.choice([0.0, 0.02])
            got = anchor.certifies(direction * scale, extra)
            assert got == _rule(collision, levers, q, direction * scale, extra)
            flips += got
    assert flips > 30


def test_exactly_no_room_left_certifies_nothing(parts):
    model, collision, _ = parts
    anchor = ClearanceAnchor(collision, chain_levers(model))
    q = model.cell.neutral
    anchor.measure(q)
    room = collision.pair_distances(q) - collision.margin - collision.DISTANCE_TOLERANCE
    assert anchor.certifies(np.zeros(7), float(room.min()) - 1e-9)
    assert not anchor.certifies(np.zeros(7), float(room.min()))


def test_a_fresh_anchor_vouches_for_nothing_until_it_has_measured(parts):
    model, collision, _ = parts
    anchor = ClearanceAnchor(collision, chain_levers(model))
    assert anchor.q is None and anchor.measurements == 0
    assert not anchor.certifies(np.zeros(7))
    q = model.cell.neutral
    assert anchor.cover(np.vstack((q, q)))
    assert anchor.measurements == 1 and np.array_equal(anchor.q, q)
    anchor.clear()
    assert not anchor.certifies(np.zeros(7))


def test_without_an_extra_only_the_margin_counts(parts):
    """By default a box need keep only the margin: at neutral (tens of centimetres from
    anything) a small box is covered, and it is not once the extra asked for exceeds the
    room, whether the anchor vouches from before or is measured anew."""
    model, collision, _ = parts
    q = model.cell.neutral
    room = collision.pair_distances(q) - collision.margin - collision.DISTANCE_TOLERANCE
    assert 0.0 < room.min() < 1.0
    box = np.vstack((q - 1e-4, q + 1e-4))
    fresh = ClearanceAnchor(collision, chain_levers(model))
    assert fresh.cover(box) and fresh.certifies(np.full(7, 1e-4))
    assert not fresh.cover(box, float(room.min()) + 0.01)  # the anchor from before
    fresh.clear()
    assert not fresh.cover(box, float(room.min()) + 0.01)  # a new anchor


def test_a_new_anchor_covers_a_box_by_its_half_width(parts):
    """A box measured anew at its centre is certified for its half width: a box just
    narrower than the room allows is covered, one just wider is not."""
    model, collision, _ = parts
    levers = chain_levers(model)
    q = model.cell.neutral
    room = collision.pair_distances(q) - collision.margin - collision.DISTANCE_TOLERANCE
    # Along the track alone, only the scene row counts: its lever is 1 per metre.
    limit = float(room[0])
    for half, covered in ((0.98 * limit, True), (1.02 * limit, False)):
        anchor = ClearanceAnchor(collision, levers)
        step = np.zeros(7)
        step[0] = half
        assert anchor.cover(np.vstack((q - step, q + step))) is covered
        assert np.array_equal(anchor.q, q)
