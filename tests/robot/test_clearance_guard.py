"""The bridge's clearance guard: a reference passes only if the step to it and the braking
from it keep the collision margin; inside the margin already, only if it comes no closer;
in contact, never by moving."""

import numpy as np
import pytest

from robot.cell import load_cell
from robot.clearance_guard import ClearanceGuard
from robot.limit_guard import LimitGuard
from robot.model import RobotModel

CYCLE = 0.004


@pytest.fixture(scope="module")
def guard():
    cell = load_cell()
    return ClearanceGuard(RobotModel(cell), LimitGuard(cell, CYCLE))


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
