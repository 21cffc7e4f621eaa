"""Inverse kinematics: round trips, warm starts, limits, unreachable and non-finite poses."""

import math

import numpy as np
import pytest

from robot.cell import load_cell
from robot.model.kinematics import RobotModel
from robot.motion.ik import FAR_TARGET, HeadIK, IKSettings, _solve_spd


@pytest.fixture(scope="module")
def model():
    return RobotModel(load_cell())


@pytest.fixture
def setup(model):
    """The cell, its model and a fresh solver for each test."""
    return model.cell, model, HeadIK(model)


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
    from aircraft.attitude import rotation as zyx_rotation

    cell, model, ik = setup
    base = model.pose(cell.neutral)
    budget = np.array([0.5, 0.4, 0.3, math.radians(15), math.radians(15), math.radians(20)])
    rng = np.random.default_rng(4)
    for _ in range(1000):
        d = rng.uniform(-1, 1, 6) * budget * 0.7
        target = base.copy()
        target[:3, 3] += d[:3]
        target[:3, :3] = zyx_rotation(*d[3:]) @ base[:3, :3]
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


def test_the_reported_residual_is_the_forward_kinematics_own_in_mm_and_degrees(setup):
    """The residual a result reports is the distance [mm] and the angle [°] between the head
    at its configuration and the target: reached (rotated and moved), and out of reach
    (moved only)."""
    cell, model, ik = setup
    base = model.pose(cell.neutral)
    for dx, dz, tilt in ((0.1, 0.0, 0.05), (3.0, 0.0, 0.0), (0.0, -4.0, 0.0)):
        target = base.copy()
        target[0, 3] += dx
        target[2, 3] += dz
        c, s = math.cos(tilt), math.sin(tilt)
        target[:3, :3] = np.array([[1, 0, 0], [0, c, -s], [0, s, c]]) @ base[:3, :3]
        result = ik.solve(target)
        assert result.reached == (dx == 0.1)
        position, angle = _residual(model, result.q, target)
        assert result.position_error_mm == pytest.approx(position * 1000, rel=1e-6, abs=1e-6)
        assert result.rotation_error_deg == pytest.approx(math.degrees(angle), rel=1e-4, abs=1e-5)
    rotated = base.copy()
    rotated[:3, :3] = np.array([[1, 0, 0], [0, 0.6, -0.8], [0, 0.8, 0.6]]) @ base[:3, :3]
    one = HeadIK(model, settings=IKSettings(max_iterations=1)).solve(rotated)
    assert one.rotation_error_deg == pytest.approx(
        math.degrees(_residual(model, one.q, rotated)[1]), rel=1e-6)


def test_a_start_already_at_the_target_takes_one_step_and_a_failure_reports_all(setup):
    cell, model, ik = setup
    result = ik.solve(model.pose(cell.neutral), cell.neutral)
    # Tracking takes one task step after its posture step, both nothing here.
    assert result.reached and result.iterations == 1
    assert np.allclose(result.q, cell.neutral, atol=1e-12, rtol=0)
    # Away from neutral, the posture step moves the axes in the task's null space only: the
    # frame stays at the target and the track comes closer to its neutral position.
    q = cell.neutral + 0.1
    result = ik.solve(model.pose(q), q)
    assert result.reached and result.iterations <= 2
    assert abs(result.q[0] - cell.neutral[0]) < 0.1 - 1e-4
    target = model.pose(cell.neutral)
    target[0, 3] += 0.05
    near = ik.solve(target)
    assert near.reached and 1 <= near.iterations <= 6
    target[0, 3] += 5.0
    assert ik.solve(target).iterations == ik.settings.max_iterations


def test_one_iteration_is_one_step_and_none_is_no_step(model):
    """With a budget of one iteration the solver takes exactly one step from the start (the
    result is not the start, and a second iteration from it improves on it)."""
    cell = model.cell
    target = model.pose(cell.neutral)
    target[:3, 3] += (0.2, -0.15, 0.1)
    one = HeadIK(model, settings=IKSettings(max_iterations=1)).solve(target)
    assert one.iterations == 1 and not one.reached
    first = _residual(model, one.q, target)[0]
    assert first < _residual(model, cell.neutral, target)[0]
    assert np.abs(one.q - cell.neutral).max() <= IKSettings().max_step + 1e-12
    two = HeadIK(model, settings=IKSettings(max_iterations=2)).solve(target)
    assert _residual(model, two.q, target)[0] < first


@pytest.mark.parametrize("track", [0.3, 0.8, -0.5, 1.7])
def test_a_held_track_stays_where_it_is_held_and_the_joints_do_the_rest(setup, track):
    """With ``track`` the carriage stays there (clamped to its range) and the joints alone
    reach a target the robot can reach from there."""
    cell, model, ik = setup
    held = min(max(track, cell.lower[0]), cell.upper[0])
    q = cell.neutral.copy()
    q[0] = held
    q[1:] += (0.1, -0.05, 0.08, 0.1, -0.1, 0.2)
    target = model.pose(q)
    result = ik.solve(target, cell.neutral, track=track)
    assert result.q[0] == held
    assert result.reached and _inside(cell, result.q)
    free = ik.solve(target, cell.neutral)  # the same target, the track free
    assert free.reached


def test_the_track_takes_most_of_a_surge_as_its_weight_says(model):
    """A 0.3 m surge of the head: at the default weight the track takes nearly all of it; at
    a weight of one (as costly as a joint) it takes less; at ten, far less."""
    cell = model.cell
    target = model.pose(cell.neutral)
    target[0, 3] += 0.3
    taken = {}
    for weight in (0.2, 1.0, 10.0):
        result = HeadIK(model, settings=IKSettings(track_weight=weight)).solve(target)
        assert result.reached
        taken[weight] = result.q[0] - cell.neutral[0]
    assert taken[0.2] > 0.25 and taken[0.2] > taken[1.0] > taken[10.0]


def test_a_warm_start_keeps_the_branch_it_is_on(setup):
    """Joint 6 nearly a full turn from neutral: started there, the solver stays on that
    turn; from neutral it finds the turn nearest neutral."""
    cell, model, ik = setup
    turned = cell.neutral.copy()
    turned[6] += 2 * math.pi - 0.3
    target = model.pose(turned)
    target[1, 3] += 0.05
    warm, cold = ik.solve(target, turned), ik.solve(target)
    assert warm.reached and abs(warm.q[6] - turned[6]) < 0.5
    assert cold.reached and abs(cold.q[6] - (turned[6] - 2 * math.pi)) < 0.5


def test_each_refusal_alone_returns_the_start_not_reached(setup):
    """A non-finite target, a non-finite start or a target beyond FAR_TARGET, each alone:
    the start (clamped, or the neutral pose for a non-finite start), not reached, infinite
    residuals, no iteration. A target at FAR_TARGET itself is tried."""
    cell, model, ik = setup
    start = cell.neutral + 0.05
    nan_target = model.pose(cell.neutral)
    nan_target[0, 0] = math.nan
    far = np.eye(4)
    far[2, 3] = FAR_TARGET * (1 + 1e-9)
    for target, q_start, expected in ((nan_target, start, start), (model.pose(cell.neutral),
                                      np.full(7, math.nan), cell.neutral), (far, start, start)):
        result = ik.solve(target, q_start)
        assert result.reached is False and result.iterations == 0
        assert result.position_error_mm == math.inf and result.rotation_error_deg == math.inf
        assert np.array_equal(result.q, np.clip(expected, cell.lower, cell.upper))
    beyond = cell.upper + 1.0
    assert np.array_equal(ik.solve(nan_target, beyond).q, cell.upper)
    at = np.eye(4)
    at[2, 3] = FAR_TARGET
    tried = ik.solve(at, start)
    assert tried.iterations == ik.settings.max_iterations and math.isfinite(tried.position_error_mm)


def test_the_cholesky_solve_falls_back_when_the_matrix_is_not_positive_definite():
    rng = np.random.default_rng(1)
    basis = rng.normal(size=(6, 6))
    spd = basis @ basis.T + np.eye(6)
    rhs = rng.normal(size=(6, 3))
    assert np.allclose(_solve_spd(spd.copy(), rhs.copy()), np.linalg.solve(spd, rhs), atol=1e-10)
    indefinite = spd - 20 * np.eye(6) * np.abs(np.linalg.eigvalsh(spd)).max()
    assert np.allclose(_solve_spd(indefinite.copy(), rhs.copy()), np.linalg.solve(indefinite, rhs),
                       atol=1e-10)


def test_near_the_wrist_singularity_frame_to_frame_motion_still_converges_quickly(setup):
    """Small frame-to-frame head motions with q5 between 3° and 12° (inside the zone where
    damping is added): nearly all reached, in two or three iterations (measured: 11 of 200
    frames short of the 0.01 mm tolerance after 60 iterations, median 2)."""
    cell, model, ik = setup
    q = cell.neutral.copy()
    q[5] = math.radians(6.0)
    rng = np.random.default_rng(9)
    iterations, unreached = [], 0
    for k in range(200):
        goal = q.copy()
        goal[1:] += rng.uniform(-0.004, 0.004, 6)
        goal[5] = math.radians(3 + 4.5 * (1 + math.sin(k / 20)))
        result = ik.solve(model.pose(goal), q)
        iterations.append(result.iterations)
        unreached += not result.reached
        assert np.isfinite(result.q).all()
        q = result.q
    assert unreached <= 20 and np.median(iterations) <= 3


def test_a_smooth_head_path_gives_smooth_axis_paths_at_every_speed(setup):
    """The head accelerating steadily from rest (0.5 m/s² forward, a slow sway beside it),
    solved frame by frame from the previous solution: every axis's third difference stays
    small (below 10 µm or µrad a frame³) through every speed: the share of the motion the
    track takes changes smoothly (a posture law that switched with the size of the frame's
    step put a 50 µm kink into the track, the arm making up for it)."""
    cell, model, ik = setup
    base = model.pose(cell.neutral)
    q, path = cell.neutral.copy(), []
    for k in range(80):
        t = k / 60
        target = base.copy()
        target[0, 3] -= 0.25 * t * t
        target[1, 3] += 0.02 * math.sin(t)
        result = ik.solve(target, q)
        assert result.reached
        q = result.q
        path.append(q)
    third = np.diff(np.array(path), 3, axis=0)
    assert np.abs(third).max() < 10e-6


def test_a_still_head_stays_still_while_the_posture_settles(setup):
    """A fixed head target, the axes started away from their posture (the track 0.45 m out,
    the arm at neutral): frame after frame the posture step moves the axes in the task's null
    space and the head stays where it is, to well under the tolerance (a solve that accepted
    the pulled pose whenever it fell within tolerance moved the head by up to 10 µm from frame
    to frame: 0.03 m/s² of specific force at 60 Hz)."""
    cell, model, ik = setup
    q = cell.neutral.copy()
    q[0] += 0.45
    target = model.pose(q)
    heads = []
    for _ in range(120):
        result = ik.solve(target, q)
        assert result.reached
        q = result.q
        heads.append(model.pose(q)[:3, 3])
    assert np.ptp(np.array(heads), axis=0).max() < 1e-7
    assert abs(q[0] - cell.neutral[0]) < 0.45 - 0.05  # the posture did settle
