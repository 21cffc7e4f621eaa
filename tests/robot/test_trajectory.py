"""Trajectory limits: targets past every limit give setpoints with no violation at all."""

import math

import numpy as np
import pytest

from robot.cell import load_cell
from robot.trajectory import CONTROLLER_CYCLE, TrajectoryLimiter, braking_speed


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
