"""The mock controller's servo: it faults on references that ask for more acceleration than
the axis has, and follows those within it."""

import numpy as np
import pytest

from robot.cell import load_cell
from robot.link_config import load_link
from robot.servo_model import ServoModel


@pytest.mark.parametrize("axis", range(7))
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_references_faster_to_change_speed_than_the_axis_can_fault_the_servo(axis, sign):
    """Per axis and direction, from rest: references whose speed grows by twice what full
    acceleration allows in a cycle (their positions consistent with that speed, no jump)
    fault the servo, naming the axis, and the axes stop; the same speed reached in steps
    of 0.9 of full acceleration is followed without a fault."""
    cell, settings = load_cell(), load_link().mock
    cycle = settings.cycle
    allowed = cell.axes[axis].acceleration * cycle  # [m/s or rad/s] of speed change a cycle
    names = ("track", "joint 1", "joint 2", "joint 3", "joint 4", "joint 5", "joint 6")

    servo = ServoModel(cell, settings)
    position, speed = cell.neutral.copy(), np.zeros(7)
    speed[axis] = sign * 2.0 * allowed
    position[axis] += speed[axis] * cycle / 2
    fault = servo.set_reference(position, speed)
    assert fault is not None and "acceleration" in fault and fault.startswith(names[axis])
    assert servo.fault == fault and not servo.velocity.any()

    servo = ServoModel(cell, settings)
    position, speed = cell.neutral.copy(), np.zeros(7)
    for _ in range(20):
        previous = speed[axis]
        speed[axis] += sign * 0.9 * allowed
        position[axis] += (previous + speed[axis]) / 2 * cycle
        assert servo.set_reference(position.copy(), speed.copy()) is None
        assert servo.step() is None
    assert servo.fault is None and sign * servo.velocity[axis] > 0
