"""The bridge's limit guard: its stopping distance is what a jerk-limited stop really
covers (Ruckig as the reference), and it refuses what it should."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from ruckig import ControlInterface, InputParameter, OutputParameter, Result, Ruckig

from robot.cell import load_cell
from robot.model.limit_guard import LimitGuard


@pytest.fixture
def guard():
    """A fresh guard for each test (it keeps its last answer)."""
    return LimitGuard(load_cell(), 0.004)


def _furthest(v0, a0, a, j):
    otg, inp, out = Ruckig(1, 0.0005), InputParameter(1), OutputParameter(1)
    inp.control_interface = ControlInterface.Velocity
    inp.current_position, inp.current_velocity, inp.current_acceleration = [0.0], [v0], [a0]
    inp.target_velocity, inp.target_acceleration = [0.0], [0.0]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [10.0], [a], [j]
    furthest = 0.0
    while otg.update(inp, out) == Result.Working:
        out.pass_to_input(inp)
        furthest = max(furthest, out.new_position[0])
    return max(furthest, out.new_position[0])


def test_stopping_distance_is_that_of_a_jerk_limited_stop(guard):
    rng = np.random.default_rng(2)
    a, j = guard.a_max[0], guard.j_max[0]
    for _ in range(300):
        v0, a0 = rng.uniform(0.0, 1.5), rng.uniform(-a, a)
        expected = _furthest(v0, a0, a, j)
        got = guard.stopping_distance(np.full(7, v0), np.full(7, a0))[0]
        assert got == pytest.approx(expected, abs=2e-5), (v0, a0)


def test_refuses_what_breaks_a_limit(guard):
    cell = load_cell()
    q, zero = cell.neutral.copy(), np.zeros(7)
    assert guard.check(q, zero, q, zero) is None
    beyond = q.copy()
    beyond[2] = cell.upper[2] + 1e-3
    assert "working limits" in guard.check(beyond, zero, beyond, zero)
    fast = zero.copy()
    fast[1] = guard.v_max[1] * 1.01
    assert "speed above" in guard.check(q, fast, q - fast * 0.004, fast)
    assert "step" in guard.check(q + 0.05, zero, q, zero)
    near = q.copy()
    near[0] = cell.upper[0] - 0.01
    toward = zero.copy()
    toward[0] = 0.5  # 10 mm from the end of the track at 0.5 m/s: cannot stop in time
    assert "stop before the limit" in guard.check(near, toward, near - toward * 0.004, toward)
    assert "non-finite" in guard.check(q * np.nan, zero, q, zero)


def test_a_command_is_admitted_only_inside_the_working_limits_and_below_the_speeds():
    """One setpoint of one axis out of place refuses the whole command, naming the axis."""
    cell = load_cell()
    guard = LimitGuard(cell, 0.004)
    positions = np.repeat(cell.neutral[None, :], 4, axis=0)
    velocities = np.zeros_like(positions)
    assert guard.admits(positions, velocities) is None
    beyond = positions.copy()
    beyond[2, 4] = cell.upper[4] + 1e-6
    assert "axis 4 (joint 4): setpoint outside the working limits" == guard.admits(beyond, velocities)
    fast = velocities.copy()
    fast[1, 0] = -cell.axes[0].speed * 1.03  # beyond the speed tolerance
    assert "axis 0 (track): setpoint speed above the limit" == guard.admits(positions, fast)
    fast[1, 0] = -cell.axes[0].speed * 1.01  # within it
    assert guard.admits(positions, fast) is None
    nan = positions.copy()
    nan[0, 6] = np.nan
    assert guard.admits(nan, velocities) == "non-finite setpoint"


@pytest.mark.parametrize("axis", range(7))
def test_an_axis_speeding_toward_either_limit_is_refused_alike(guard, axis):
    """Per axis, a reference that speeds up toward a limit, with less room than the stop
    from there (Ruckig) needs but more than a stop already braking needs: refused toward
    the upper limit and toward the lower one, and so is the mirror image of any reference
    the guard refuses (the limits are met the same way in both directions)."""
    cell = load_cell()
    a, j, cycle = guard.a_max[axis], guard.j_max[axis], guard.cycle
    speed, push = 0.5 * cell.axes[axis].speed, 0.5 * a
    speeding = _furthest(speed, push, a, j)
    braking = _furthest(speed, -push, a, j)
    room = (speeding + braking) / 2
    assert braking + 1e-3 < room < speeding - 1e-3
    for sign, limit in ((1.0, cell.upper[axis]), (-1.0, cell.lower[axis])):
        q, v, previous = cell.neutral.copy(), np.zeros(7), np.zeros(7)
        q[axis] = limit - sign * room
        v[axis] = sign * speed
        previous[axis] = sign * (speed - push * cycle)  # faster than a cycle ago
        assert "stop before the limit" in guard.check(q, v, q - v * cycle, previous)
        previous[axis] = sign * (speed + push * cycle)  # braking: the room suffices
        assert guard.check(q, v, q - v * cycle, previous) is None
    rng = np.random.default_rng(40 + axis)
    middle = (cell.lower + cell.upper) / 2
    for _ in range(300):
        q = cell.neutral.copy()
        q[axis] = cell.upper[axis] - rng.uniform(0.0, 2 * speeding)
        v, previous = np.zeros(7), np.zeros(7)
        v[axis] = rng.uniform(0.0, cell.axes[axis].speed)
        previous[axis] = v[axis] + rng.uniform(-1, 1) * a * cycle
        mirrored = [2 * middle - x if k == 0 else -x for k, x in enumerate((q, v, previous))]
        assert (guard.stoppable(q, v, previous)[axis]
                == guard.stoppable(*mirrored)[axis])


def _rest(v0, a0, a, j):
    """Where a time-optimal jerk-limited stop from speed v0 and acceleration a0 comes to
    rest, and the furthest it goes either way on the way (Ruckig, 0.5 ms steps)."""
    otg, inp, out = Ruckig(1, 0.0005), InputParameter(1), OutputParameter(1)
    inp.control_interface = ControlInterface.Velocity
    inp.current_position, inp.current_velocity, inp.current_acceleration = [0.0], [v0], [a0]
    inp.target_velocity, inp.target_acceleration = [0.0], [0.0]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [100.0], [a], [j]
    low = high = 0.0
    while otg.update(inp, out) == Result.Working:
        out.pass_to_input(inp)
        low, high = min(low, out.new_position[0]), max(high, out.new_position[0])
    return out.new_position[0], min(low, out.new_position[0]), max(high, out.new_position[0])


@settings(max_examples=300, deadline=None, derandomize=True)
@given(axis=st.integers(0, 6), speed=st.floats(-1.0, 1.0), push=st.floats(-1.0, 1.0))
def test_braking_travel_is_where_ruckig_comes_to_rest_in_either_direction(axis, speed, push):
    """Any axis, moving either way or at rest, speeding up or already braking (within its
    limits): the braking travel the guards use is how far Ruckig's stop goes in the
    direction of motion (of the acceleration, from rest)."""
    guard = LimitGuard(load_cell(), 0.004)
    a, j, v_max = guard.a_max[axis], guard.j_max[axis], guard.v_max[axis] / 1.02
    v0, a0 = speed * v_max, push * a
    previous = np.zeros(7)
    velocity = np.zeros(7)
    velocity[axis] = v0
    previous[axis] = v0 - a0 * guard.cycle  # the mean acceleration over the last cycle is a0
    _, low, high = _rest(v0, a0, a, j)
    travel = guard.braking_travel(velocity, previous)[axis]
    direction = np.sign(v0) if v0 != 0 else np.sign(a0)
    furthest = high if direction > 0 else low if direction < 0 else 0.0
    assert travel == pytest.approx(furthest, abs=2e-5 + 1e-4 * abs(furthest))


def _names(axis: int) -> str:
    return f"axis {axis} ({'track' if axis == 0 else f'joint {axis}'})"


def _calm(cell):
    """A reference at rest in the middle of every range, with its previous one the same."""
    q = (cell.lower + cell.upper) / 2
    return q.copy(), np.zeros(7), q.copy(), np.zeros(7)


@pytest.mark.parametrize("axis", range(7))
def test_each_check_alone_flags_its_axis_at_just_past_its_bound_and_passes_at_it(guard, axis):
    """Every bound of :meth:`LimitGuard.check` on its own, on each axis and in both
    directions: a reference exactly at the bound passes (the bounds are inclusive), one
    just past it is refused with one line naming the axis and the bound."""
    cell = load_cell()
    assert guard.check(*_calm(cell)) is None
    for sign in (1.0, -1.0):
        # Position: exactly at the limit (at rest), then a micrometre past it.
        p, v, p0, v0 = _calm(cell)
        limit = cell.upper[axis] if sign > 0 else cell.lower[axis]
        p[axis] = p0[axis] = limit
        assert guard.check(p, v, p0, v0) is None
        p[axis] = p0[axis] = limit + sign * 1e-6
        assert guard.check(p, v, p0, v0) == f"{_names(axis)}: position outside the working limits"
        # Speed: exactly the limit (no step, no change), then just past it, from the far
        # end of the range (room to stop).
        p, v, p0, v0 = _calm(cell)
        p[axis] = p0[axis] = cell.lower[axis] if sign > 0 else cell.upper[axis]
        v[axis] = v0[axis] = sign * guard.v_max[axis]
        assert guard.check(p, v, p0, v0) is None
        v[axis] = v0[axis] = sign * guard.v_max[axis] * (1 + 1e-9)
        assert guard.check(p, v, p0, v0) == f"{_names(axis)}: speed above the limit"
        # Step: exactly full speed for one cycle from zero, then just more.
        p, v, p0, v0 = _calm(cell)
        p[axis] = 0.0  # inside every axis's range; the step from 0 is exact
        p0[axis] = p[axis] - sign * guard.step_max[axis]
        assert abs(p[axis] - p0[axis]) == guard.step_max[axis]
        assert guard.check(p, v, p0, v0) is None
        p0[axis] = p[axis] - sign * guard.step_max[axis] * (1 + 1e-9)
        assert guard.check(p, v, p0, v0) == f"{_names(axis)}: step larger than full speed allows"
        # Speed change: exactly full acceleration for one cycle from rest, then just more.
        p, v, p0, v0 = _calm(cell)
        v[axis] = sign * guard.dv_max[axis]
        assert guard.check(p, v, p0, v0) is None
        v[axis] = sign * guard.dv_max[axis] * (1 + 1e-9)
        assert (guard.check(p, v, p0, v0)
                == f"{_names(axis)}: speed change above the acceleration limit")
        # Too fast to stop: full speed, a centimetre from the limit it runs toward.
        p, v, p0, v0 = _calm(cell)
        p[axis] = p0[axis] = limit - sign * 0.01
        v[axis] = v0[axis] = sign * guard.v_max[axis] / 1.02
        assert guard.check(p, v, p0, v0) == f"{_names(axis)}: too fast to stop before the limit"
    p, v, p0, v0 = _calm(cell)
    v[axis] = np.inf
    assert guard.check(p, v, p0, v0) == "non-finite reference"


def test_the_speed_and_speed_change_bounds_are_the_cells_within_the_tolerance():
    cell = load_cell()
    guard = LimitGuard(cell, 0.004, tolerance=1.05)
    speeds = np.array([a.speed for a in cell.axes])
    accelerations = np.array([a.acceleration for a in cell.axes])
    assert guard.v_max == pytest.approx(speeds * 1.05, rel=1e-15)
    assert guard.step_max == pytest.approx(speeds * 1.05 * 0.004, rel=1e-15)
    assert guard.dv_max == pytest.approx(accelerations * 1.05 * 0.004, rel=1e-15)


@pytest.mark.parametrize("axis", range(7))
def test_a_stop_that_ends_exactly_at_the_limit_is_allowed_and_spare_room_is_asked_for(guard, axis):
    """An axis whose stop ends right at the limit it runs toward may go on; asked to keep
    spare room, it must have that much more; an axis at rest may stand at a limit."""
    cell = load_cell()
    for sign, limit in ((1.0, cell.upper[axis]), (-1.0, cell.lower[axis])):
        v, previous = np.zeros(7), np.zeros(7)
        v[axis] = previous[axis] = sign * 0.5 * cell.axes[axis].speed
        travel = guard.braking_travel(v, previous)[axis]
        assert np.sign(travel) == sign
        q = (cell.lower + cell.upper) / 2
        q[axis] = limit - travel
        assert guard.stoppable(q, v, previous)[axis]
        assert not guard.stoppable(q, v, previous, spare=0.01)[axis]
        q[axis] = limit - travel - sign * 0.011
        assert guard.stoppable(q, v, previous, spare=0.01)[axis]
        q[axis] = limit - travel + sign * 1e-5
        assert not guard.stoppable(q, v, previous)[axis]


def test_braking_travel_answers_the_same_reference_once_and_never_another_from_memory(guard):
    """Asked twice of the same reference the guard answers from what it kept (the same
    array); asked of any other, it works the answer out afresh."""
    rng = np.random.default_rng(3)
    cell = load_cell()
    speeds = np.array([a.speed for a in cell.axes])
    a = rng.uniform(-0.5, 0.5, 7) * speeds
    b = rng.uniform(-0.5, 0.5, 7) * speeds
    first = guard.braking_travel(a, b)
    assert guard.braking_travel(a.copy(), b.copy()) is first
    # Each sequence shares arrays with the one before, in every order.
    for velocity, previous in ((b, b), (a, a), (b, a), (a, b), (b, b)):
        fresh = LimitGuard(cell, 0.004).braking_travel(velocity, previous)
        assert np.array_equal(guard.braking_travel(velocity, previous), fresh)


@pytest.mark.parametrize("axis", range(7))
def test_a_command_exactly_at_the_limits_is_admitted_and_just_past_is_refused_naming_its_axis(axis):
    cell = load_cell()
    guard = LimitGuard(cell, 0.004)
    positions = np.repeat(cell.neutral[None, :], 3, axis=0)
    velocities = np.zeros_like(positions)
    for limit, sign in ((cell.upper[axis], 1.0), (cell.lower[axis], -1.0)):
        at = positions.copy()
        at[1, axis] = limit
        assert guard.admits(at, velocities) is None
        at[1, axis] = limit + sign * 1e-9
        assert guard.admits(at, velocities) == f"{_names(axis)}: setpoint outside the working limits"
        fast = velocities.copy()
        fast[2, axis] = sign * guard.v_max[axis]
        assert guard.admits(positions, fast) is None
        fast[2, axis] = sign * guard.v_max[axis] * (1 + 1e-9)
        assert guard.admits(positions, fast) == f"{_names(axis)}: setpoint speed above the limit"
