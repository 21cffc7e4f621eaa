"""The robot motion stage end to end: whatever the head is asked to do, the setpoints break
no limit, collide with nothing and keep the margin."""

import math

import numpy as np
import pytest

from robot.cell import load_cell
from robot.joint_command import CONTROLLER_CYCLE
from robot.model.kinematics import RobotModel
from robot.motion.stage import RobotMotionStage


@pytest.fixture(scope="module")
def model():
    return RobotModel(load_cell())


def _rotation(roll, pitch, yaw):
    from aircraft.attitude import rotation as zyx_rotation

    return zyx_rotation(roll, pitch, yaw)


def _check(stage, frames, sample_every=4):
    cell = stage.model.cell
    v_max = np.array([a.speed for a in cell.axes])
    a_max = np.array([a.acceleration for a in cell.axes])
    j_max = np.array([a.jerk for a in cell.axes])
    positions = np.vstack([f.command.positions for f in frames])
    velocities = np.vstack([f.command.velocities for f in frames])
    accelerations = np.vstack([f.command.accelerations for f in frames])
    jerk = np.diff(accelerations, axis=0) / CONTROLLER_CYCLE
    assert np.isfinite(positions).all()
    assert np.all(positions >= cell.lower) and np.all(positions <= cell.upper)
    assert np.all(np.abs(velocities) <= v_max) and np.all(np.abs(accelerations) <= a_max)
    assert np.all(np.abs(jerk) <= j_max * (1 + 1e-9))
    clearances = [stage.collision.clearance(p).distance for p in positions[::sample_every]]
    assert min(clearances) >= stage.collision.margin
    return min(clearances)


def test_head_pushed_past_the_workspace_edge_on_every_axis(model):
    """Each of the six head axes in turn is driven out and back (1.0, 0.8, 0.6 m; 30, 30,
    40°: past the head envelope in x and pitch), then a NaN cue: every setpoint inside every
    limit, collision-free and outside the margin; unreachable poses are reported."""
    stage = RobotMotionStage(model)
    stage.reset()
    amplitudes = (1.0, 0.8, 0.6, math.radians(30), math.radians(30), math.radians(40))
    frames = []
    k = 0
    for axis, amplitude in enumerate(amplitudes):
        for j in range(240):
            value = amplitude * math.sin(math.pi * j / 120)
            position, angles = np.zeros(3), np.zeros(3)
            if axis < 3:
                position[axis] = value
            else:
                angles[axis - 3] = value
            frames.append(stage.step(k / 60, position, _rotation(*angles)))
            k += 1
    frames.append(stage.step(k / 60, np.full(3, math.nan), np.eye(3)))
    _check(stage, frames)
    assert any(e.layer == "ik" for e in stage.events)


def test_recorded_cue_series(model, fly_jsbsim):
    """The optimal filter's cues for the whole LROP circuit run through the stage with zero
    violations and zero collisions, every head pose reached."""
    from pipeline.cueing.config import load_config
    from pipeline.cueing.washouts.registry import make_stage

    samples = fly_jsbsim("lrop-08r-circuit").samples
    series = make_stage("optimal", load_config()).run(samples)
    stage = RobotMotionStage(model)
    stage.reset()
    frames = [stage.step(series.t[k], series.position[k], series.cue(k).rotation())
              for k in range(len(series))]
    _check(stage, frames, sample_every=20)
    assert all(f.reached for f in frames)


def test_pose_inside_an_obstacle_is_refused(model):
    """A head pose 1.5 m down (the cabin into the floor and the track): the stage keeps a
    safe configuration, records the collision event and never comes inside the margin."""
    stage = RobotMotionStage(model)
    stage.reset()
    frames = []
    for k in range(180):
        depth = -min(1.5, 1.5 * k / 90)
        frames.append(stage.step(k / 60, np.array((0.0, 0.0, depth)), np.eye(3)))
    _check(stage, frames)
    assert any(e.layer == "collision" for e in stage.events)


def test_chain_levers_bound_every_motion(model):
    """For random configurations and small random axis changes, no point of the cabin (its
    corners, the head) or of the flange moves further than the lever bound says."""
    import itertools

    from robot.model.clearance_anchor import chain_levers

    cell = model.cell
    levers = chain_levers(model)
    half = np.array(cell.collision.cabin_size) / 2
    center = np.array(cell.collision.cabin_center)
    local = [center + half * np.array(s) for s in itertools.product((-1.0, 1.0), repeat=3)]
    rng = np.random.default_rng(21)

    def points(q):
        poses = model.poses(q)
        cabin = poses["cabin"]
        return np.array([cabin[:3, :3] @ p + cabin[:3, 3] for p in local]
                        + [poses["head"][:3, 3], poses["flange"][:3, 3]])

    for _ in range(300):
        q = rng.uniform(cell.lower, cell.upper)
        dq = rng.normal(0, 0.02, 7)
        moved = np.linalg.norm(points(q + dq) - points(q), axis=1).max()
        assert moved <= float(np.abs(dq) @ levers)


def _pose_at_clearance(collision, joint, direction, distance):
    """The neutral pose with one joint turned (direction ±1) until the closest pair is
    ``distance`` [m] apart (bisection on the exact distance)."""
    neutral = collision.model.cell.neutral
    lo, hi = 0.0, 2.0
    for _ in range(40):
        mid = (lo + hi) / 2
        q = neutral.copy()
        q[joint] += direction * mid
        if collision.clearance(q).distance > distance:
            lo = mid
        else:
            hi = mid
    q = neutral.copy()
    q[joint] += direction * lo
    return q


@pytest.mark.parametrize("joint, direction", [(5, -1), (3, 1), (1, -1)],
                         ids=["cabin-elbow", "cabin-track", "cabin-wall"])
def test_from_inside_the_prediction_clearance_the_head_returns_to_neutral(model, joint, direction):
    """At rest 0.064 m from an obstacle (outside the margin, inside margin + the prediction
    clearance), under the neutral cue: the stage moves again, and the head is back at its
    neutral pose within 15 s, every setpoint on the way keeping the margin."""
    stage = RobotMotionStage(model)
    start = _pose_at_clearance(stage.collision, joint, direction, 0.064)
    stage.reset(start)
    frames = [stage.step(k / 60, np.zeros(3), np.eye(3)) for k in range(900)]
    _check(stage, frames, sample_every=1)
    head = model.pose(frames[-1].command.positions[-1], "head")
    assert np.linalg.norm(head[:3, 3] - stage.neutral_head[:3, 3]) < 1e-3
    assert stage.collision.clearance(frames[-1].command.positions[-1]).distance > 0.2


def test_inside_the_prediction_clearance_only_a_path_that_keeps_the_margin_passes(model):
    """0.064 m from the track at rest: a frame whose setpoints creep toward the track but
    whose braking point would be inside the margin is refused; one that moves away passes;
    and a step too long for its box to be certified is refused even between two clear
    points (the path between them is what counts)."""
    stage = RobotMotionStage(model)
    start = _pose_at_clearance(stage.collision, 3, 1, 0.064)  # cabin to track
    step = np.zeros(7)
    step[3] = 0.0002  # [rad]: about 0.5 mm of clearance a step
    toward = start + np.outer(np.arange(1, 5), step)
    away = start - np.outer(np.arange(1, 5), step)
    into = _pose_at_clearance(stage.collision, 3, 1, 0.03)
    assert stage._path_keeps_margin(start, away, away[-1] - step)
    assert stage._path_keeps_margin(start, toward, toward[-1] + step)
    assert not stage._path_keeps_margin(start, toward, into)
    assert not stage._path_keeps_margin(start, np.vstack((toward[:2], into)), into)
    far = start - 100 * step
    assert stage.collision.keeps_margin(far)
    assert not stage._path_keeps_margin(start, far[None, :], far)


def _rest(cell, command):
    """The configurations [every 12 ms] of a time-optimal jerk-limited stop (Ruckig, each
    axis on its own) from the last setpoint of ``command``, its point of rest last."""
    from ruckig import ControlInterface, InputParameter, OutputParameter, Result, Ruckig, Synchronization

    otg, inp, out = Ruckig(7, CONTROLLER_CYCLE), InputParameter(7), OutputParameter(7)
    inp.control_interface, inp.synchronization = ControlInterface.Velocity, Synchronization.No
    inp.current_position = command.positions[-1].tolist()
    inp.current_velocity = command.velocities[-1].tolist()
    inp.current_acceleration = command.accelerations[-1].tolist()
    inp.target_velocity, inp.target_acceleration = [0.0] * 7, [0.0] * 7
    inp.max_velocity = [10.0] * 7
    inp.max_acceleration = [a.acceleration for a in cell.axes]
    inp.max_jerk = [a.jerk for a in cell.axes]
    path = []
    while otg.update(inp, out) == Result.Working:
        out.pass_to_input(inp)
        path.append(np.array(out.new_position))
    path.append(np.array(out.new_position))
    return path[::3] + [path[-1]]


@pytest.mark.parametrize("direction, speed", [((0.0, 0.0, -1.0), 1.0), ((0.0, 0.0, -1.0), 2.0),
                                              ((0.7, 0.0, -0.7), 1.0), ((0.7, 0.0, -0.7), 2.0)],
                         ids=["down-1", "down-2", "forward-down-1", "forward-down-2"])
def test_driven_at_the_floor_every_frame_can_still_brake_outside_the_margin(model, direction, speed):
    """The head driven 1.5 m at the floor at 1 or 2 m/s from neutral (far outside margin +
    prediction clearance): braking to rest from the end of any frame (Ruckig from its last
    setpoint) keeps the prediction clearance besides the margin all the way, and every frame
    the stage plans without braking leaves the point where the limiter says its axes would
    come to rest outside the margin."""
    stage = RobotMotionStage(model)
    stage.reset()
    margin, extra = stage.collision.margin, stage.PREDICTION_CLEARANCE
    planned = 0
    for k in range(150):
        depth = min(1.5, speed * k / 60)
        n_events = len(stage.events)
        frame = stage.step(k / 60, depth * np.array(direction), np.eye(3))
        for q in frame.command.positions:
            assert stage.collision.clearance(q).distance >= margin, k
        for q in _rest(model.cell, frame.command):
            assert stage.collision.clearance(q).distance >= margin + extra, k
        if len(stage.events) == n_events:
            planned += 1
            stop = stage.limiter.stop_point()
            assert stage.collision.clearance(stop).distance >= margin, k
    assert planned > 30 and any(e.layer == "collision" for e in stage.events)


def _sway_and_roll(k):
    """A cue well inside the workspace: 0.1 m of sway at 0.25 Hz, 0.05 m of heave at 0.2 Hz
    and 4° of roll at 0.2 Hz, at frame k."""
    t = k / 60
    position = np.array([0.0, 0.1 * math.sin(2 * math.pi * 0.25 * t),
                         0.05 * math.sin(2 * math.pi * 0.2 * t)])
    return position, _rotation(math.radians(4) * math.sin(2 * math.pi * 0.2 * t), 0.0, 0.0)


def test_the_head_follows_a_cue_inside_the_workspace(model):
    """The head pose of each frame's target is the cue's (to IK precision), and the head at
    each frame's last setpoint follows it within a few millimetres once under way."""
    stage = RobotMotionStage(model)
    stage.reset()
    errors = []
    for k in range(480):
        position, rotation = _sway_and_roll(k)
        frame = stage.step(k / 60, position, rotation)
        wanted = stage.head_target(position, rotation)
        assert frame.reached and np.isfinite(frame.target).all()
        at_target = model.pose(frame.target, "head")
        assert np.linalg.norm(at_target[:3, 3] - wanted[:3, 3]) < 1e-4
        assert np.abs(at_target[:3, :3] - wanted[:3, :3]).max() < 1e-4
        if k >= 60:
            delivered = model.pose(frame.command.positions[-1], "head")
            errors.append(np.linalg.norm(delivered[:3, 3] - wanted[:3, 3]))
    assert np.median(errors) < 0.005 and max(errors) < 0.05
    assert not stage.events


def test_head_target_is_a_rigid_pose_moved_by_the_cue(model):
    stage = RobotMotionStage(model)
    neutral = stage.head_target(np.zeros(3), np.eye(3))
    assert neutral.shape == (4, 4) and np.array_equal(neutral[3], [0.0, 0.0, 0.0, 1.0])
    assert np.allclose(neutral, model.pose(model.cell.neutral, "head"), atol=1e-12)
    rotation = _rotation(0.1, -0.05, 0.2)
    moved = stage.head_target(np.array([0.1, -0.2, 0.3]), rotation)
    assert np.allclose(moved[:3, 3], neutral[:3, 3] + [0.1, -0.2, 0.3], atol=1e-12)
    assert np.allclose(moved[:3, :3], rotation @ neutral[:3, :3], atol=1e-12)


def test_the_controller_cycle_and_the_frame_period_are_the_stages_own(model):
    """Setpoints come on the cycle asked for (4.032 ms as on an IRC5), and a 50 Hz stage
    covers its 20 ms frames: 5 setpoints a frame on the 4 ms grid."""
    irc5 = RobotMotionStage(model, cycle=0.004032)
    irc5.reset()
    command = irc5.step(0.0, np.zeros(3), np.eye(3)).command
    assert command.cycle == 0.004032 and irc5.limiter.frame == 1 / 60
    fifty = RobotMotionStage(model, frame=1 / 50)
    fifty.reset()
    counts = [len(fifty.step(k / 50, np.zeros(3), np.eye(3)).command) for k in range(10)]
    assert counts == [5] * 10 and fifty.limiter.cycle == CONTROLLER_CYCLE
    both = RobotMotionStage(model, cycle=0.005, frame=1 / 40)
    both.reset()
    assert [len(both.step(k / 40, np.zeros(3), np.eye(3)).command) for k in range(4)] == [5] * 4


def test_an_unreachable_cue_is_reported_once_per_episode_and_after_a_reset(model):
    """From the first frame of a fresh or reset stage: one 'ik' event when the cue leaves
    the reachable poses, at that frame's time, none while it stays out, another the next
    time it goes out."""
    stage = RobotMotionStage(model)
    stage.reset()
    far = np.array([0.0, 0.0, 5.0])
    for k in range(20):
        assert not stage.step(k / 60, far, np.eye(3)).reached
    assert [(e.t, e.layer) for e in stage.events] == [(0.0, "ik")]
    assert stage.events[0].message.startswith("t=0.000 s: head pose not reachable; closest ")
    for k in range(20, 200):
        stage.step(k / 60, np.zeros(3), np.eye(3))
    assert stage.step(200 / 60, np.zeros(3), np.eye(3)).reached
    stage.step(201 / 60, far, np.eye(3))
    assert [e.t for e in stage.events if e.layer == "ik"] == [0.0, 201 / 60]
    stage.reset()
    assert stage.events == []
    stage.step(0.5, far, np.eye(3))
    assert [(e.t, e.layer) for e in stage.events] == [(0.5, "ik")]


def test_a_reset_starts_the_setpoints_where_it_says(model):
    stage = RobotMotionStage(model)
    start = model.cell.neutral.copy()
    start[[0, 1, 6]] += (0.2, 0.3, -0.4)
    stage.reset(start)
    command = stage.step(0.0, np.zeros(3), np.eye(3)).command
    assert np.abs(command.positions[0] - start).max() < 1e-3


def test_driven_slowly_into_the_floor_the_stage_keeps_its_bearings(model):
    """The head lowered at 0.3 m/s to 1.5 m below neutral (the floor is nearer): every frame
    target finite and keeping the margin, the head down to within 2 cm of the margin (the
    filter stops it there, not further away), each collision the filter reports recorded
    once with its frame's time, and a frame that brakes targets its own last setpoint."""
    stage = RobotMotionStage(model)
    stage.reset()
    margin = stage.collision.margin
    closest, braked = math.inf, 0
    for k in range(600):
        t = k / 60
        frame = stage.step(t, np.array([0.0, 0.0, -min(1.5, 0.3 * t)]), np.eye(3))
        assert np.isfinite(frame.target).all(), k
        assert stage.collision.clearance(frame.target).distance >= margin, k
        closest = min(closest, *(stage.collision.clearance(q).distance
                                 for q in frame.command.positions))
        new = [e for e in stage.events if e.t == t]
        assert all(e.layer in ("ik", "collision") and e.message.startswith(f"t={t:.3f} s: ")
                   for e in new)
        if any(e.message.endswith("braking") for e in new):
            braked += 1
            assert np.array_equal(frame.target, frame.command.positions[-1])
    assert margin <= closest < margin + 0.02
    filtered = [e for e in stage.events
                if e.layer == "collision" and not e.message.endswith("braking")]
    assert len(filtered) == len(stage.collision.events) > 10
    assert all(isinstance(e.t, float) for e in stage.events)
    for event, reported in zip(filtered, stage.collision.events, strict=True):
        assert f"{reported.pair[0]} and {reported.pair[1]} at {reported.distance:.3f} m" in event.message
        assert reported.pair[0] != reported.pair[1]
    assert braked > 10


@pytest.mark.parametrize("start", ["near the track", "at neutral, then a jump"])
def test_a_cue_straight_into_an_obstacle_is_scaled_back_from_where_the_stage_is(model, start):
    """The head sent 1.5 m down at once: on the first frame after a reset near the track,
    or after frames the clearance anchor vouched for at neutral. The collision filter
    scales the step back from where the stage last was: every target finite and keeping
    the margin."""
    stage = RobotMotionStage(model)
    if start == "near the track":
        stage.reset(_pose_at_clearance(stage.collision, 3, 1, 0.064))
    else:
        stage.reset()
        for k in range(30):
            stage.step(k / 60, np.zeros(3), np.eye(3))
    for k in range(30, 90):
        frame = stage.step(k / 60, np.array([0.3, 0.0, -1.5]), np.eye(3))
        assert np.isfinite(frame.target).all(), k
        assert stage.collision.clearance(frame.target).distance >= stage.collision.margin, k
    assert any(e.layer == "collision" for e in stage.events)
