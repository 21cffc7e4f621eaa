"""The collision filter: nothing that collides or comes inside the margin is passed on."""

import math

import numpy as np
import pytest

from robot.cell import load_cell
from robot.model.collision import CollisionFilter
from robot.model.kinematics import RobotModel


@pytest.fixture(scope="module")
def model():
    return RobotModel(load_cell())


@pytest.fixture
def setup(model):
    """The cell, its model and a fresh filter for each test."""
    return model.cell, model, CollisionFilter(model)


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


# An independent geometric reference: the shapes the module docstring describes, placed from
# the model's own frames, and every pair's distance found by convex minimisation (scipy) instead
# of FCL.

_NAMES = ("base", "upper-arm", "elbow", "forearm", "wrist")


def _shapes(model, q):
    """Capsules (name, a, b, radius), the cabin (rotation, centre, half sizes) and the pilot
    (centre, radius) at q, from the model's frames."""
    import pinocchio as pin

    m, d = model.model, model.data
    pin.framesForwardKinematics(m, d, q)
    joints = [d.oMi[m.getJointId(f"joint_{k}")] for k in range(1, 7)]
    origins = [j.translation.copy() for j in joints]
    flange = d.oMf[model.frame_ids["flange"]].translation.copy()
    ends = [(origins[0] + 0.5 * joints[0].rotation[:, 2], origins[1]), (origins[1], origins[2]),
            (origins[2], origins[3]), (origins[3], origins[4]), (origins[4], flange)]
    geometry = model.cell.collision
    capsules = [(name, a, b, r) for name, (a, b), r in zip(_NAMES, ends, geometry.link_radii,
                                                           strict=True)]
    cabin = d.oMf[model.frame_ids["cabin"]]
    box = (cabin.rotation.copy(), cabin.act(np.array(geometry.cabin_center)),
           np.array(geometry.cabin_size) / 2)
    pilot = (d.oMf[model.frame_ids["head"]].translation.copy(), geometry.pilot_radius)
    return capsules, box, pilot


def _minimise(f, n):
    """The smallest value of f over [-1, 1]^n (f convex: one local search finds it)."""
    from scipy.optimize import minimize, minimize_scalar

    if n == 1:
        return float(minimize_scalar(lambda t: f([t]), bounds=(-1.0, 1.0), method="bounded",
                                     options={"xatol": 1e-7}).fun)
    return float(minimize(f, np.zeros(n), method="L-BFGS-B", bounds=[(-1.0, 1.0)] * n,
                          options={"ftol": 1e-15, "gtol": 1e-10}).fun)


def _to_aabb(p, lo, hi):
    return float(np.sum((p - np.clip(p, lo, hi)) ** 2))


def _reference(model, q):
    """(scene distances by pair, cabin-link distances in SELF_CARRIERS order) [m]; 0 for
    shapes that overlap."""
    capsules, (rotation, centre, half), (head, pilot_radius) = _shapes(model, q)
    geometry = model.cell.collision
    scene = {}
    for obstacle in geometry.obstacles:
        lo = np.array(obstacle.center) - np.array(obstacle.size) / 2
        hi = np.array(obstacle.center) + np.array(obstacle.size) / 2
        for name, a, b, r in capsules:
            if name == "base" and obstacle.name in geometry.base_stands_on:
                continue
            d2 = _minimise(lambda u, a=a, b=b, lo=lo, hi=hi:
                           _to_aabb(a + (u[0] + 1) / 2 * (b - a), lo, hi), 1)
            scene[(obstacle.name, name)] = max(math.sqrt(d2) - r, 0.0)
        d2 = _minimise(lambda u, lo=lo, hi=hi: _to_aabb(centre + rotation @ (half * u), lo, hi), 3)
        scene[(obstacle.name, "cabin")] = math.sqrt(d2)
        scene[(obstacle.name, "pilot")] = max(math.sqrt(_to_aabb(head, lo, hi)) - pilot_radius, 0.0)
    own = []
    for _name, a, b, r in capsules[:4]:
        def gap(u, a=a, b=b):
            point = centre + rotation @ (half * u[:3])
            return float(np.sum((point - (a + (u[3] + 1) / 2 * (b - a))) ** 2))
        own.append(max(math.sqrt(_minimise(gap, 4)) - r, 0.0))
    return scene, own


def _configurations(cell, count, seed, filt=None, near=0.12):
    """Configurations around neutral; with ``filt``, each moved along a random direction
    from neutral until something is ``near`` [m] from the closest object (bisection), so
    that every link in turn comes close to something."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        direction = rng.normal(0, 0.5, 7) * [0.5, 1, 1, 1, 1, 1, 1]
        if filt is None:
            yield np.clip(cell.neutral + direction, cell.lower, cell.upper)
            continue
        lo, hi = 0.0, 3.0
        for _ in range(30):
            mid = (lo + hi) / 2
            q = np.clip(cell.neutral + mid * direction, cell.lower, cell.upper)
            if filt.clearance(q).distance > near:
                lo = mid
            else:
                hi = mid
        yield np.clip(cell.neutral + lo * direction, cell.lower, cell.upper)


def _each_shape_closest(cell, filt, per_shape=3):
    """Random configurations over the whole working range in which each moving shape in
    turn is the one closest to the scene (10 to 300 mm from it, as the filter says; the
    reference then checks the filter)."""
    rng = np.random.default_rng(12)
    found: dict[str, list] = {}
    for _ in range(3000):
        q = cell.lower + (cell.upper - cell.lower) * rng.uniform(0, 1, 7)
        scene, _ = filt.distances(q)
        name = scene.pair[1]
        if 0.01 < scene.distance < 0.3 and len(found.setdefault(name, [])) < per_shape:
            found[name].append(q)
    return [q for qs in found.values() for q in qs]


def test_distances_are_those_of_the_described_shapes(setup):
    """Configurations around neutral and others brought 12 cm from something along random
    directions (so that each link in turn is the closest): every distance FCL reports, scene
    and cabin-link, is the distance between the shapes the module describes, to a
    millimetre, and the closest scene pair is named as it is."""
    cell, model, _ = setup
    filt = CollisionFilter(model)
    compared, closest_shapes = 0, set()
    configurations = [*_configurations(cell, 8, 3), *_configurations(cell, 8, 4, filt),
                      *_each_shape_closest(cell, filt)]
    for q in configurations:
        scene, own = filt.distances(q)
        reference, reference_own = _reference(model, q)
        closest = min(reference.values())
        if closest > 2e-3:
            assert scene.distance == pytest.approx(closest, abs=1e-3)
            pair = min(reference, key=reference.get)
            second = sorted(reference.values())[1]
            if second - closest > 2e-3:
                assert set(scene.pair) == set(pair), (scene, pair)
                closest_shapes.add(pair[1])
            compared += 1
        else:
            assert scene.distance < 2e-3
        for got, expected in zip(own, reference_own, strict=True):
            if expected > 2e-3:
                assert got.distance == pytest.approx(expected, abs=1e-3)
            else:
                assert got.distance < 2e-3
    assert compared > 15
    assert len(closest_shapes) >= 4, closest_shapes  # links and cabin, each closest in turn


@pytest.mark.parametrize("extra", [0.0, 0.05])
def test_safe_means_the_margin_and_the_extra_are_kept(setup, extra):
    """safe(q, extra) is never true when some pair is closer than margin + extra, and always
    true when every pair is further than that by the grown box's corner excess."""
    cell, model, _ = setup
    filt = CollisionFilter(model, clearances=(0.05,))
    wanted = filt.margin + extra
    seen = {True: 0, False: 0}
    configurations = [*_configurations(cell, 10, 5), *_configurations(cell, 8, 6, filt, 0.06),
                      *_configurations(cell, 8, 7, filt, 0.11), *_each_shape_closest(cell, filt, 2)]
    assert not filt.safe(np.full(7, math.nan)) and not filt.keeps_margin(np.full(7, math.nan))
    for q in configurations:
        scene, own = _reference(model, q)
        closest = min(min(scene.values()), min(own))
        safe = filt.safe(q, extra)
        seen[safe] += 1
        if safe:
            assert closest >= wanted - 1e-3
        if closest >= wanted * math.sqrt(3) + 1e-3:
            assert safe
        assert filt.keeps_margin(q) == (closest >= filt.margin + filt.DISTANCE_TOLERANCE) or (
            abs(closest - filt.margin - filt.DISTANCE_TOLERANCE) < 1e-3)
    assert seen[True] >= 5 and seen[False] >= 5


def test_pair_distances_are_the_scene_then_each_cabin_link_pair(setup):
    cell, _, filt = setup
    for q in _configurations(cell, 5, 8):
        scene, own = filt.distances(q)
        assert np.array_equal(filt.pair_distances(q), [scene.distance, *(c.distance for c in own)])
        assert [c.pair for c in own] == [("cabin", n) for n in ("base", "upper-arm", "elbow",
                                                                 "forearm")]


def test_a_scaled_back_step_is_the_furthest_safe_point_on_the_segment(setup):
    """Toward a configuration in the floor: the result lies on the segment from the last
    safe configuration (accepted, not only reset), keeps the margin, and one bisection step
    further does not; the event names the pair and the candidate's distance and the
    fraction kept. A non-finite candidate is held, its distance not a number."""
    cell, _, filt = setup
    filt.reset(cell.neutral)
    start = cell.neutral.copy()
    start[1] = 0.3
    filt.accept(start)
    candidate = start.copy()
    candidate[2], candidate[3] = math.radians(80.0), math.radians(30.0)
    result = filt.filter(candidate)
    event = filt.events[-1]
    step = candidate - start
    assert np.allclose(result, start + event.fraction * step, atol=1e-12)
    assert 0.0 < event.fraction < 1.0
    assert filt.keeps_margin(result)
    assert not filt.keeps_margin(start + (event.fraction + 0.5 ** filt.bisection_steps) * step)
    at_candidate = filt.clearance(candidate)  # in contact: FCL's -1, whichever pair
    assert "floor" in event.pair and event.distance == at_candidate.distance
    held = filt.filter(np.full(7, math.nan))
    assert np.array_equal(held, result) and math.isnan(filt.events[-1].distance)


def test_a_configuration_of_whole_numbers_is_a_configuration(setup):
    """q given as a list of Python integers (1 m of track, 1 rad on joint 5) is measured as
    the same floats would be."""
    _, _, filt = setup
    whole = [1, 0, 0, 0, 0, 1, 0]
    floats = np.array(whole, dtype=float)
    assert filt.clearance(whole) == filt.clearance(floats)
    assert filt.safe(whole) == filt.safe(floats) and filt.keeps_margin(whole)
    filt.reset(whole)
    assert np.array_equal(filt.filter(whole), floats)


def test_a_cell_with_no_obstacles_has_nothing_to_meet_but_itself(model):
    """With the scene emptied, the scene's closest pair is none (at infinity, unnamed); the
    cabin is still measured against the robot's own links, and the neutral pose is safe."""
    import dataclasses

    cell = model.cell
    bare = dataclasses.replace(cell, collision=dataclasses.replace(
        cell.collision, obstacles=(), base_stands_on=()))
    filt = CollisionFilter(RobotModel(bare))
    scene, own = filt.distances(cell.neutral)
    assert scene.distance == math.inf and scene.pair == ("", "")
    assert len(own) == len(CollisionFilter.SELF_CARRIERS)
    assert filt.clearance(cell.neutral) == min(own, key=lambda c: c.distance)
    assert filt.safe(cell.neutral)
    # Reaching down into where the floor was is now free.
    q = cell.neutral.copy()
    q[2], q[3] = math.radians(80.0), math.radians(30.0)
    assert filt.safe(q)


def test_separation_gradients_are_the_distances_derivatives(setup):
    """The nearest points' gradients against differences of the distances themselves, on
    configurations around the cell (FCL's distances are accurate to about 1e-6 m, so the
    differences step 1e-4 and the tolerance is a few percent of a unit gradient)."""
    cell, _, filt = setup
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(20):
        q = cell.neutral + rng.uniform(-0.15, 0.15, 7) * (cell.upper - cell.lower)
        distances, gradient = filt.separation_gradients(q)
        assert np.allclose(distances, filt.separations(q))
        for j in range(7):
            ahead, behind = q.copy(), q.copy()
            ahead[j] += 1e-4
            behind[j] -= 1e-4
            numeric = (filt.separations(ahead) - filt.separations(behind)) / 2e-4
            apart = distances > 0
            assert np.allclose(gradient[apart, j], numeric[apart], atol=0.03), (q, j)
            checked += int(apart.sum())
    assert checked > 1000


def test_separation_gradients_of_chosen_pairs_only(setup):
    """Pairs left out are not measured (infinite, no gradient); the others as measured."""
    cell, _, filt = setup
    q = cell.neutral + 0.1
    distances, gradient = filt.separation_gradients(q)
    chosen = np.arange(len(distances)) % 2 == 0
    some, some_gradient = filt.separation_gradients(q, pairs=chosen)
    assert np.allclose(some[chosen], distances[chosen])
    assert np.allclose(some_gradient[chosen], gradient[chosen])
    assert np.all(np.isinf(some[~chosen])) and not some_gradient[~chosen].any()
    near, near_gradient = filt.separation_gradients(q, within=float(np.median(distances)))
    assert np.allclose(near, distances)
    far = distances >= np.median(distances)
    assert not near_gradient[far].any() and np.allclose(near_gradient[~far], gradient[~far])


def test_the_moving_shapes_are_those_the_filter_describes(setup):
    """What the 3-D view draws: each capsule between its joint origins, the cabin box and
    the pilot sphere where the model's frames put them, at their true sizes."""
    cell, model, filt = setup
    for q in _configurations(cell, 10, seed=5):
        capsules, (rotation, centre, half), (head, radius) = _shapes(model, q)
        shapes = filt.moving_shapes(q)
        assert [name for name, _, _ in shapes] == [*_NAMES, "cabin", "pilot"]
        for (name, a, b, r), (drawn, shape, pose) in zip(capsules, shapes[:5], strict=True):
            assert drawn == name and shape.radius == r and shape.lz == pytest.approx(np.linalg.norm(b - a))
            assert pose[:3, 3] == pytest.approx((a + b) / 2, abs=1e-9)
            assert pose[:3, 2] == pytest.approx((b - a) / np.linalg.norm(b - a), abs=1e-9)
        _, box, box_pose = shapes[5]
        assert np.array(box.side) == pytest.approx(2 * half)
        assert box_pose[:3, :3] == pytest.approx(rotation) and box_pose[:3, 3] == pytest.approx(centre)
        _, sphere, sphere_pose = shapes[6]
        assert sphere.radius == radius and sphere_pose[:3, 3] == pytest.approx(head)


def test_the_closest_points_are_the_closest_pairs(setup):
    cell, _, filt = setup
    for q in _configurations(cell, 10, seed=6, filt=filt):
        clearance, p1, p2 = filt.closest_points(q)
        assert clearance.distance == pytest.approx(filt.separations(q).min(), abs=1e-9)
        assert np.linalg.norm(p1 - p2) == pytest.approx(clearance.distance, abs=1e-6)
