"""The bridge's clearance guard: a reference passes only if the step to it and the braking
from it keep the collision margin; inside the margin already, only if it comes no closer;
in contact, never by moving."""

import numpy as np
import pytest

from robot.cell import load_cell
from robot.model.clearance_guard import BRAKING_SAMPLES, ClearanceGuard
from robot.model.kinematics import RobotModel
from robot.model.limit_guard import LimitGuard

CYCLE = 0.004


@pytest.fixture(scope="module")
def model():
    return RobotModel(load_cell())


@pytest.fixture
def guard(model):
    """A fresh guard for each test (its anchor remembers)."""
    return ClearanceGuard(model, LimitGuard(model.cell, CYCLE))


def _joint2(guard, distance):
    """Joint 2 turned forward from neutral until the cabin is ``distance`` [m] from the track
    (bisection on the exact distance)."""
    neutral = guard.collision.model.cell.neutral
    lo, hi = 0.0, 1.0
    for _ in range(40):
        mid = (lo + hi) / 2
        q = neutral.copy()
        q[2] += mid
        if guard.collision.clearance(q).distance > distance:
            lo = mid
        else:
            hi = mid
    q = neutral.copy()
    q[2] += lo
    return q


def _moving(q, speed):
    """A reference one cycle on from q with joint 2 at ``speed`` [rad/s], and the previous
    one (the same speed: no acceleration)."""
    velocity = np.zeros(7)
    velocity[2] = speed
    return q + velocity * CYCLE, velocity, q, velocity


def test_slow_motion_well_clear_passes(guard):
    q = guard.collision.model.cell.neutral
    assert guard.check(*_moving(q, 0.05)) is None


def test_braking_into_the_track_is_refused_while_the_reference_is_clear(guard):
    """0.15 m from the track at 0.8 rad/s toward it: the reference keeps the margin, the stop
    the bridge could still make from it does not."""
    q = _joint2(guard, 0.15)
    position, velocity, previous, previous_velocity = _moving(q, 0.8)
    assert guard.collision.keeps_margin(position)
    stop = guard.stop_point(position, velocity, previous_velocity)
    assert not guard.collision.keeps_margin(stop)
    assert "not certified" in guard.check(position, velocity, previous, previous_velocity)


def test_inside_the_margin_it_may_leave_but_not_come_closer(guard):
    q = _joint2(guard, 0.045)  # 5 mm inside the 0.05 m margin
    assert guard.check(*_moving(q, -0.02)) is None
    assert guard.check(*_moving(q, 0.0)) is None  # holding where it is
    assert "closer" in guard.check(*_moving(q, 0.02))


def test_in_contact_no_motion_passes(guard):
    """FCL says -1 for any contact, however deep: nothing moving can be told apart."""
    q = _joint2(guard, 0.0)
    q[2] += 0.02
    assert guard.collision.clearance(q).distance < 0
    assert guard.check(*_moving(q, 0.02)) is not None
    assert guard.check(*_moving(q, -0.02)) is not None


def test_a_brisk_start_well_clear_passes_on_its_braking_path(guard):
    """Three axes speeding up at neutral (0.27 m from anything): the box around the
    reference and its braking point is too large for the chain levers' bound, the braking
    path itself is certified, and the reference passes."""
    neutral = guard.collision.model.cell.neutral
    velocity = np.array([0.0, 0.0, 0.15, 0.12, 0.0, -0.3, 0.0])
    previous_velocity = velocity * 0.96  # speeding up hard: 1.2 to 3 rad/s²
    position = neutral + velocity * CYCLE
    stop = guard.stop_point(position, velocity, previous_velocity)
    assert not guard.anchor.cover(np.vstack((neutral, position, stop)))
    assert guard.check(position, velocity, neutral, previous_velocity) is None


def _independent_stop(limits, position, velocity, acceleration):
    """Where each axis comes to rest braking time-optimally on its own (Ruckig's online
    stepping at 0.5 ms, from the given acceleration): written apart from the guard."""
    from ruckig import ControlInterface, InputParameter, OutputParameter, Result, Ruckig, Synchronization

    otg, inp, out = Ruckig(7, 0.0005), InputParameter(7), OutputParameter(7)
    inp.control_interface = ControlInterface.Velocity
    inp.synchronization = Synchronization.No  # each axis stops as fast as it can
    inp.current_position, inp.current_velocity = list(position), list(velocity)
    inp.current_acceleration = list(acceleration)
    inp.target_velocity, inp.target_acceleration = [0.0] * 7, [0.0] * 7
    inp.max_velocity = [100.0] * 7
    inp.max_acceleration, inp.max_jerk = limits.a_max.tolist(), limits.j_max.tolist()
    while otg.update(inp, out) == Result.Working:
        out.pass_to_input(inp)
    return np.array(out.new_position)


@pytest.mark.parametrize("seed", range(6))
def test_the_braking_path_runs_from_the_reference_to_where_a_full_stop_rests(guard, seed):
    """From any reference (speeds up to the limits, accelerations within and far beyond
    them, either sign), the path starts at the reference and ends where an independent
    full-deceleration stop comes to rest, with the acceleration of the last cycle clipped
    to what the axes can have."""
    limits = guard.limits
    rng = np.random.default_rng(seed)
    position = guard.collision.model.cell.neutral + rng.uniform(-0.2, 0.2, 7)
    velocity = rng.uniform(-1, 1, 7) * limits.v_max / 1.02
    acceleration = rng.uniform(-1, 1, 7) * limits.a_max * (3.0 if seed % 2 else 0.9)
    previous_velocity = velocity - acceleration * CYCLE
    path = guard.braking_path(position, velocity, previous_velocity)
    assert len(path) == BRAKING_SAMPLES + 1
    assert np.array_equal(path[0], position)
    clipped = np.clip(acceleration, -limits.a_max, limits.a_max)
    rest = _independent_stop(limits, position, velocity, clipped)
    assert np.abs(path[-1] - rest).max() < 1e-5
    coarse = ClearanceGuard(guard.collision.model, limits, samples=2)
    assert len(coarse.braking_path(position, velocity, previous_velocity)) == 3


def test_the_last_piece_of_the_braking_path_counts(model):
    """Followed at one instant only (the reference, then rest), a stop that ends inside the
    margin is refused although the step to the reference is clear."""
    guard = ClearanceGuard(model, LimitGuard(model.cell, CYCLE), samples=1)
    q = _joint2(guard, 0.15)
    position, velocity, previous, previous_velocity = _moving(q, 0.8)
    assert guard.anchor.cover(np.vstack((previous, position)))
    assert "not certified" in guard.check(position, velocity, previous, previous_velocity)


def test_within_the_distance_tolerance_of_the_margin_it_counts_as_inside(guard):
    """Half a tolerance outside the margin (where no anchor can vouch), a reference moving
    away passes as one inside the margin would; one moving closer does not."""
    tolerance = guard.collision.DISTANCE_TOLERANCE
    q = _joint2(guard, guard.margin + tolerance / 2)
    assert guard.margin < guard.collision.clearance(q).distance < guard.margin + tolerance
    assert guard.check(*_moving(q, -0.02)) is None
    assert guard.check(*_moving(q, 0.02)).startswith("inside the margin, it would come closer")


def test_a_refusal_is_one_line_naming_the_margin_and_the_closest_pair(guard):
    q = _joint2(guard, 0.15)
    position, velocity, previous, previous_velocity = _moving(q, 0.8)
    stop = guard.stop_point(position, velocity, previous_velocity)
    closest = min((guard.collision.clearance(x) for x in (position, stop)),
                  key=lambda c: c.distance)
    assert closest.pair[0] != closest.pair[1]
    assert guard.check(position, velocity, previous, previous_velocity) == (
        f"its braking path is not certified clear (margin {guard.margin:.3f} m; closest at "
        f"the reference or its braking point: {closest.pair[0]} and {closest.pair[1]}, "
        f"{closest.distance:.3f} m)")
    inside = _joint2(guard, 0.045)
    message = guard.check(*_moving(inside, 0.02))
    assert message.startswith("inside the margin, it would come closer (margin 0.050 m; ")
    assert "\n" not in message
    nan = position.copy()
    nan[3] = np.nan
    assert guard.check(nan, velocity, previous, previous_velocity) == "non-finite reference"
