"""Trajectory limits: targets past every limit give setpoints with no violation at all."""

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from robot.cell import load_cell
from robot.joint_command import CONTROLLER_CYCLE
from robot.motion.trajectory import TrajectoryLimiter
from robot.speed_window import braking_speed


@pytest.fixture(scope="module")
def cell():
    return load_cell()


def _limits(cell):
    return (np.array([a.speed for a in cell.axes]), np.array([a.acceleration for a in cell.axes]),
            np.array([a.jerk for a in cell.axes]))


def _run(cell, targets):
    limiter = TrajectoryLimiter(cell)
    limiter.reset(cell.neutral)
    commands = [limiter.step(t) for t in targets]
    p = np.vstack([c.positions for c in commands])
    v = np.vstack([c.velocities for c in commands])
    a = np.vstack([c.accelerations for c in commands])
    return commands, p, v, a


def test_no_violation_when_targets_go_past_every_limit(cell):
    """Sinusoids of 1.3× each axis's range, jumps and a NaN frame: positions, velocities,
    accelerations and jerks all stay inside the cell's limits."""
    rng = np.random.default_rng(5)
    span, mid = (cell.upper - cell.lower) / 2, (cell.upper + cell.lower) / 2
    targets = []
    for k in range(2400):
        target = mid + 1.3 * span * np.sin(0.4 * k / 60 + np.arange(7))
        if k % 400 == 200:
            target = target + rng.normal(0, 1, 7)
        if k == 1000:
            target = np.full(7, math.nan)
        targets.append(target)
    _, p, v, a = _run(cell, targets)
    v_max, a_max, j_max = _limits(cell)
    assert np.all(p >= cell.lower) and np.all(p <= cell.upper)
    assert np.all(np.abs(v) <= v_max) and np.all(np.abs(a) <= a_max)
    jerk = np.diff(a, axis=0) / CONTROLLER_CYCLE
    assert np.all(np.abs(jerk) <= j_max * (1 + 1e-9))
    assert np.isfinite(p).all()


def test_setpoints_cover_the_frame_on_the_controller_grid(cell):
    commands, _, _, _ = _run(cell, [cell.neutral] * 10)
    assert all(len(c) in (4, 5) and c.cycle == CONTROLLER_CYCLE for c in commands)
    # The grid keeps pace with the frames: 250 setpoints a second at 60 frames a second.
    total = sum(len(c) for c in commands)
    assert abs(total * CONTROLLER_CYCLE - len(commands) / 60) <= CONTROLLER_CYCLE
    starts = [c.t for c in commands]
    # Each command starts one cycle after the last setpoint of the one before.
    ends = [c.t + (len(c) - 1) * c.cycle for c in commands]
    assert np.array(starts[1:]) == pytest.approx(np.array(ends[:-1]) + CONTROLLER_CYCLE)


def test_follows_a_slow_target(cell):
    """A target moving well inside the limits is followed closely."""
    targets = [cell.neutral + 0.05 * math.sin(0.5 * k / 60) for k in range(600)]
    commands, _, _, _ = _run(cell, targets)
    assert np.abs(commands[-1].positions[-1] - targets[-1]).max() < 0.01


def test_braking_speed():
    """From the returned speed the stopping distance v²/2a + v·a/j equals the distance."""
    v = braking_speed(0.5, 2.0, 10.0)
    assert v * v / 4.0 + v * 0.2 == pytest.approx(0.5)
    assert braking_speed(0.0, 2.0, 10.0) == 0.0 and braking_speed(-1.0, 2.0, 10.0) == 0.0


def _rest_path_stays_inside(cell, position, velocity, acceleration):
    """Brakes every axis from the given state to rest with Ruckig at the cell's acceleration
    and jerk, each axis on its own as the bridge's stops brake them (an independent stop,
    not the limiter's own estimate; synchronised, a fast axis would be slowed to the
    slowest's time and brake over a longer way than any stop of the cell does): True when
    no axis passes a position limit on the way."""
    from ruckig import (
        ControlInterface,
        InputParameter,
        OutputParameter,
        Result,
        Ruckig,
        Synchronization,
    )

    _, a_max, j_max = _limits(cell)
    otg, inp, out = Ruckig(7, 0.001), InputParameter(7), OutputParameter(7)
    inp.control_interface = ControlInterface.Velocity
    inp.synchronization = Synchronization.No
    inp.current_position = list(position)
    inp.current_velocity = list(velocity)
    inp.current_acceleration = list(acceleration)
    inp.target_velocity, inp.target_acceleration = [0.0] * 7, [0.0] * 7
    inp.max_velocity = [10.0] * 7
    inp.max_acceleration, inp.max_jerk = a_max.tolist(), j_max.tolist()
    tolerance = 1e-9
    while True:
        result = otg.update(inp, out)
        p = np.array(out.new_position)
        if np.any(p < cell.lower - tolerance) or np.any(p > cell.upper + tolerance):
            return False
        if result != Result.Working:
            return True
        out.pass_to_input(inp)


_FRAME_TARGETS = st.lists(
    st.tuples(st.sampled_from(["random", "beyond", "hold", "nan", "jump", "sweep", "sweep",
                               "sweep"]),
              st.integers(min_value=0, max_value=2**31 - 1)),
    min_size=1, max_size=40)


@given(start=st.integers(min_value=0, max_value=2**31 - 1), frames=_FRAME_TARGETS)
@example(start=239, frames=[("random", 1), ("jump", 0), ("random", 1), ("beyond", 1),
                            ("random", 0), ("random", 0), ("random", 0), ("random", 0),
                            ("random", 5694000), ("random", 1)])
@settings(max_examples=60, deadline=None)
def test_from_any_reachable_state_no_limit_is_passed_and_rest_stays_inside(start, frames):
    """From any start inside the working limits and any stream of targets (anywhere in or
    far beyond the range, held, NaN, jumping, or sweeping steadily toward and past the
    limits at up to 90 % of the axes' speed), every setpoint keeps every position, velocity
    and acceleration limit, and from every frame's end the axes can still brake to rest (as
    Ruckig brakes them) without passing a position limit, in either direction."""
    cell = load_cell()
    v_max, a_max, _ = _limits(cell)
    span = cell.upper - cell.lower
    rng = np.random.default_rng(start)
    limiter = TrajectoryLimiter(cell)
    limiter.reset(cell.lower + span * rng.uniform(0.0, 1.0, 7))
    target = limiter.state[0]
    sweep = rng.uniform(-0.9, 0.9, 7) * v_max / 60  # a frame's travel of a steady sweep
    for kind, seed in frames:
        pick = np.random.default_rng(seed)
        if kind == "sweep":
            target = np.where(np.isfinite(target), target, limiter.state[0]) + sweep
        elif kind == "random":
            target = cell.lower + span * pick.uniform(0.0, 1.0, 7)
        elif kind == "beyond":
            target = cell.lower + span * pick.choice([-3.0, -0.2, 1.2, 4.0], 7)
        elif kind == "nan":
            target = np.where(pick.uniform(size=7) < 0.5, math.nan, target)
        elif kind == "jump":
            target = np.where(pick.uniform(size=7) < 0.5, cell.upper, cell.lower)
        command = limiter.step(target)
        assert np.all(command.positions >= cell.lower) and np.all(command.positions <= cell.upper)
        assert np.all(np.abs(command.velocities) <= v_max)
        assert np.all(np.abs(command.accelerations) <= a_max)
        assert _rest_path_stays_inside(cell, *limiter.state)


@pytest.mark.parametrize("seed", range(8))
def test_the_stop_point_is_where_a_full_stop_rests_or_beyond_it(cell, seed):
    """From the state after brisk random frames: per axis, the stop point lies in the
    direction of motion no nearer than where a full stop (Ruckig, each axis on its own, at the
    limiter's own acceleration and jerk) comes to rest, at the documented bound, and inside
    the working limits (an axis momentarily at rest but accelerating goes the way of its
    acceleration); an axis at rest and not accelerating stops where it is."""
    from ruckig import ControlInterface, InputParameter, OutputParameter, Result, Ruckig, Synchronization

    limiter = TrajectoryLimiter(cell)
    limiter.reset(cell.neutral)
    rng = np.random.default_rng(seed)
    span = cell.upper - cell.lower
    for _ in range(rng.integers(3, 30)):
        limiter.step(cell.lower + span * rng.uniform(0, 1, 7))
    if seed % 2:  # some axes caught at the instant they reverse: at rest, accelerating
        snapshot = list(limiter.snapshot())
        snapshot[1] = [0.0 if k % 2 else v for k, v in enumerate(snapshot[1])]
        limiter.restore(tuple(snapshot))
    position, velocity, acceleration = limiter.state
    stop = limiter.stop_point()
    otg, inp, out = Ruckig(7, 0.0005), InputParameter(7), OutputParameter(7)
    inp.control_interface, inp.synchronization = ControlInterface.Velocity, Synchronization.No
    inp.current_position, inp.current_velocity = position.tolist(), velocity.tolist()
    inp.current_acceleration = acceleration.tolist()
    inp.target_velocity, inp.target_acceleration = [0.0] * 7, [0.0] * 7
    inp.max_velocity = [100.0] * 7
    inp.max_acceleration, inp.max_jerk = limiter.a_max.tolist(), limiter.j_max.tolist()
    while otg.update(inp, out) == Result.Working:
        out.pass_to_input(inp)
    rest = np.array(out.new_position)
    direction = np.where(velocity != 0, np.sign(velocity), np.sign(acceleration))
    moving = direction != 0
    gone, planned = (rest - position) * direction, (stop - position) * direction
    assert np.all(planned[moving] >= gone[moving] - 1e-6)
    # The bound itself: easing off any push first (p/j s), then v²/2a + v·a/j.
    a, j = limiter.a_max, limiter.j_max
    push = np.maximum(acceleration * direction, 0.0)
    speed = np.abs(velocity) + push**2 / (2 * j)
    bound = (np.abs(velocity) * push / j + push**3 / (3 * j**2)
             + speed**2 / (2 * a) + speed * a / j)
    expected = np.clip(position + direction * bound, limiter.lower, limiter.upper)
    assert np.allclose(stop[moving], expected[moving], rtol=0, atol=1e-12)
    assert np.all((stop >= limiter.lower) & (stop <= limiter.upper))
    assert np.all(stop[~moving] == position[~moving])
    still = TrajectoryLimiter(cell)
    still.reset(cell.neutral)
    assert np.array_equal(still.stop_point(), np.clip(cell.neutral, still.lower, still.upper))


def test_a_restored_snapshot_plans_the_same_frame_again(cell):
    limiter = TrajectoryLimiter(cell)
    limiter.reset(cell.neutral)
    rng = np.random.default_rng(4)
    for _ in range(5):
        limiter.step(cell.neutral + rng.uniform(-0.3, 0.3, 7))
    snapshot = limiter.snapshot()
    target = cell.neutral + rng.uniform(-0.3, 0.3, 7)
    first = limiter.step(target)
    limiter.step(cell.neutral)  # something else happens meanwhile
    limiter.restore(snapshot)
    again = limiter.step(target)
    assert again.t == first.t
    for a, b in ((first.positions, again.positions), (first.velocities, again.velocities),
                 (first.accelerations, again.accelerations)):
        assert np.array_equal(a, b)


def test_hold_brings_every_axis_to_rest_no_further_than_its_stop_point(cell):
    """Held frame after frame from full motion, each axis goes no further than the stop point
    said and comes to rest; setpoints keep every limit on the way."""
    limiter = TrajectoryLimiter(cell)
    limiter.reset(cell.neutral)
    for k in range(20):
        limiter.step(cell.neutral + 0.5 * np.sin(0.3 * k + np.arange(7)))
    position, velocity, _ = limiter.state
    stop = limiter.stop_point()
    direction = np.sign(velocity)
    commands = [limiter.hold() for _ in range(240)]
    p = np.vstack([c.positions for c in commands])
    furthest = np.where(direction > 0, p.max(axis=0), np.where(direction < 0, p.min(axis=0), position))
    assert np.all((furthest - stop) * direction <= 1e-9)
    assert np.abs(commands[-1].velocities[-1]).max() < 1e-9
    v_max, a_max, _ = _limits(cell)
    assert np.all(np.abs(np.vstack([c.velocities for c in commands])) <= v_max)
    assert np.all(np.abs(np.vstack([c.accelerations for c in commands])) <= a_max)


@pytest.mark.parametrize("axis, sign", [(0, 1.0), (0, -1.0), (2, 1.0), (5, -1.0)])
def test_a_smooth_sweep_into_a_limit_brakes_in_time(cell, axis, sign):
    """A target sweeping into an axis's limit, its speed brought up smoothly to 90 % of the
    axis's (so that the setpoints follow it on the spline, not by Ruckig), and held at the
    limit: the smooth setpoints give way to braking early enough that no setpoint passes
    the limit and from every frame's end the axis can still come to rest inside."""
    v_max, a_max, _ = _limits(cell)
    limiter = TrajectoryLimiter(cell)
    limiter.reset(cell.neutral)
    target = cell.neutral.copy()
    for k in range(900):
        speed = 0.9 * v_max[axis] * 0.5 * (1 - math.cos(math.pi * min(k / 180, 1.0)))
        target[axis] += sign * speed / 60
        command = limiter.step(target)
        assert np.all(command.positions >= cell.lower) and np.all(command.positions <= cell.upper)
        assert np.all(np.abs(command.velocities) <= v_max)
        assert _rest_path_stays_inside(cell, *limiter.state)
    limit = cell.upper[axis] if sign > 0 else cell.lower[axis]
    assert abs(limiter.state[0][axis] - limit) < 1e-3  # it got there


def test_the_setpoints_reach_a_smooth_target_by_the_end_of_its_frame(cell):
    """Targets sampled from a smooth motion (track and wrist, 2 rad/s sinusoids) at the end
    of each frame: the setpoints follow the motion itself, not a copy of it a frame or more
    late (the best-fitting delay is under a controller cycle; a spline of the targets alone
    runs a frame behind), and within 0.1 mm or mrad of it."""
    limiter = TrajectoryLimiter(cell)
    limiter.reset(cell.neutral)
    amplitude, omega = np.zeros(7), 2.0
    amplitude[[0, 4]] = 0.05
    times, positions = [], []
    for k in range(1, 480):
        command = limiter.step(cell.neutral + amplitude * math.sin(omega * k / 60))
        times.append(command.t + np.arange(len(command)) * command.cycle)
        positions.append(command.positions - cell.neutral)
    t, p = np.concatenate(times), np.vstack(positions)
    settled = t > 2.0

    def error(delay):
        motion = np.outer(np.sin(omega * (t[settled] - delay)), amplitude)
        return np.abs(p[settled] - motion)[:, [0, 4]].max()

    delays = np.arange(0.0, 0.04, 0.001)
    best = delays[int(np.argmin([error(d) for d in delays]))]
    assert best < CONTROLLER_CYCLE
    assert error(0.0) < 1e-4
