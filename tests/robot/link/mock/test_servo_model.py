"""The mock controller's servo: it faults on references that ask for more acceleration than
the axis has, and follows those within it."""

import dataclasses
import math

import numpy as np
import pytest

from robot.cell import load_cell
from robot.link.config import load_link
from robot.link.mock.servo_model import ServoModel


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


class _ReferenceServo:
    """The servo of the module docstring written again, axis by axis in plain floats: a
    delay line, the first-order reference filter (exact for a held input), the position
    gain with speed feed-forward, drives saturating in acceleration then speed, and the
    supervision faults."""

    def __init__(self, cell, settings, start):
        self.s = settings
        self.v = [a.speed for a in cell.axes]
        self.a = [a.acceleration for a in cell.axes]
        self.lo, self.hi = list(cell.lower), list(cell.upper)
        self.k = 1.0 - math.exp(-settings.cycle * 2.0 * math.pi * settings.filter_hz)
        self.x = list(map(float, start))
        self.vel = [0.0] * 7
        self.ref, self.ref_v = list(self.x), [0.0] * 7
        self.f, self.f_v = list(self.x), [0.0] * 7
        self.queue = [(list(self.ref), list(self.ref_v))] * settings.delay_cycles
        self.since = 0
        self.fault = None
        self.worst_lag = 0.0

    def set_reference(self, position, speed, steps=1):
        if self.fault:
            return self.fault
        n, tol, T = max(self.since + 1, steps), self.s.speed_tolerance, self.s.cycle
        reasons = (
            [i for i in range(7) if not self.lo[i] - 1e-6 <= position[i] <= self.hi[i] + 1e-6],
            [i for i in range(7) if abs(speed[i]) > tol * self.v[i]],
            [i for i in range(7)
             if abs(position[i] - self.ref[i]) > self.s.max_step_cycles * n * T * self.v[i]],
            [i for i in range(7) if abs(speed[i] - self.ref_v[i]) > n * T * tol * self.a[i]],
        )
        for kind, axes in zip(("limit", "speed", "jump", "acceleration"), reasons, strict=True):
            if axes:
                return self._trip(kind, axes[0])
        self.ref, self.ref_v, self.since = list(position), list(speed), 0
        return None

    def _trip(self, kind, axis):
        self.fault = (kind, axis)
        self.vel = [0.0] * 7
        self.ref, self.ref_v = list(self.x), [0.0] * 7
        return self.fault

    def step(self):
        self.since += 1
        if self.fault:
            return None
        self.queue.append((list(self.ref), list(self.ref_v)))
        ref, ref_v = self.queue.pop(0)
        T, tol = self.s.cycle, self.s.speed_tolerance
        commands = []
        for i in range(7):
            self.f[i] += self.k * (ref[i] - self.f[i])
            self.f_v[i] += self.k * (ref_v[i] - self.f_v[i])
            commands.append(self.s.position_gain * (self.f[i] - self.x[i]) + self.f_v[i])
        over = [abs(c) / self.v[i] for i, c in enumerate(commands)]
        if max(o - tol for o in over) > 0:
            return self._trip("servo speed", over.index(max(over)))
        lag = [abs(self.f[i] - self.x[i]) / self.v[i] for i in range(7)]
        if max(lag) > 0.1:
            return self._trip("deviation", lag.index(max(lag)))
        for i in range(7):
            change = min(max(commands[i] - self.vel[i], -self.a[i] * T), self.a[i] * T)
            self.vel[i] = min(max(self.vel[i] + change, -self.v[i]), self.v[i])
            self.x[i] += self.vel[i] * T
        self.worst_lag = max(self.worst_lag, *(abs(self.f[i] - self.x[i]) for i in range(7)))
        return None


_KINDS = {"reference beyond the joint limit": "limit",
          "speed reference above the axis's maximum": "speed", "jump in the reference": "jump",
          "the references ask for more acceleration than the axis has": "acceleration",
          "speed above the axis's maximum": "servo speed",
          "position deviation beyond supervision": "deviation"}
_AXES = ("track", "joint 1", "joint 2", "joint 3", "joint 4", "joint 5", "joint 6")


def _as_reference_fault(fault):
    if fault is None:
        return None
    axis, _, kind = fault.partition(": ")
    return _KINDS[kind], _AXES.index(axis)


@pytest.mark.parametrize("gain, filter_hz, delay, tolerance, seed, brisk", [
    (5.0, 20.0, 2, 1.05, 0, 0.9), (12.0, 8.0, 0, 1.05, 1, 0.9), (2.0, 40.0, 5, 1.2, 2, 0.95),
    (5.0, 20.0, 2, 1.05, 3, 1.03), (20.0, 3.0, 1, 1.1, 4, 1.08), (5.0, 20.0, 2, 1.05, 5, 1.2)])
def test_the_servo_moves_as_the_documented_model_does(gain, filter_hz, delay, tolerance, seed,
                                                       brisk):
    """Random references (smooth; some axes up to ``brisk`` times their speed, past which
    the drives saturate and the supervision trips; some cycles without a reference, some
    sent late) against the documented model written apart: the same positions, speeds,
    planned references, faults (kind and axis), worst lag and worst jump, cycle by cycle."""
    cell = load_cell()
    settings = dataclasses.replace(load_link().mock, position_gain=gain, filter_hz=filter_hz,
                                   delay_cycles=delay, speed_tolerance=tolerance)
    rng = np.random.default_rng(seed)
    span = cell.upper - cell.lower
    speeds = np.array([a.speed for a in cell.axes])
    accelerations = np.array([a.acceleration for a in cell.axes])
    # Each axis from near one end of its range toward the other, A (1 - cos wt), peaking at
    # up to ``brisk`` times its speed at under half its acceleration (where its range allows).
    direction = rng.choice([-1.0, 1.0], 7)
    start = np.where(direction > 0, cell.lower + 0.05 * span, cell.upper - 0.05 * span)
    servo, reference = ServoModel(cell, settings, start), _ReferenceServo(cell, settings, start)
    assert np.array_equal(servo.position, start)
    omega = 0.4 * accelerations / (brisk * speeds) * rng.uniform(0.6, 1.0, 7)
    amplitude = direction * np.minimum(brisk * speeds / omega, 0.44 * span)
    # The reference starts where the servo stands, at rest: A (1 - cos wt).
    position_at = lambda t: start + amplitude * (1 - np.cos(omega * t))  # noqa: E731
    speed_at = lambda t: amplitude * omega * np.sin(omega * t)  # noqa: E731
    t, worst_jump, faults, saturated, since = 0.0, 0.0, 0, 0, 0
    last = start.copy()
    for k in range(2500):
        t = k * settings.cycle
        position, speed = position_at(t), speed_at(t)
        if rng.uniform() < 0.9:
            steps = 1 if rng.uniform() < 0.9 else 2
            expected = reference.set_reference(position, speed, steps)
            if servo.fault is None:  # the jump of every reference taken or tripped on
                cycles = max(since + 1, steps)
                worst_jump = max(worst_jump, float((np.abs(position - last) / cycles).max()))
            got = servo.set_reference(position, speed, steps)
            assert _as_reference_fault(got) == expected, k
            if got is None:
                last, since = position.copy(), 0
        since += 1
        assert _as_reference_fault(servo.step()) == reference.step(), k
        assert _as_reference_fault(servo.fault) == reference.fault, k
        assert np.allclose(servo.position, reference.x, rtol=0, atol=1e-9), k
        assert np.allclose(servo.velocity, reference.vel, rtol=0, atol=1e-9), k
        assert np.allclose(servo.planned, reference.f, rtol=0, atol=1e-9), k
        faults += servo.fault is not None
        saturated += bool((np.abs(servo.velocity) >= speeds * (1 - 1e-12)).any())
    assert servo.max_tracking_error == pytest.approx(reference.worst_lag, abs=1e-9)
    assert servo.max_tracking_error > 0
    assert servo.max_jump == pytest.approx(worst_jump, rel=1e-12)
    if brisk < 1:
        assert servo.fault is None and faults == 0
    else:  # the drives saturated, then the supervision tripped on the commanded speed
        assert saturated > 0 and servo.fault.endswith("speed above the axis's maximum")


def test_a_tripped_servo_stays_where_it_stopped_and_reports_its_fault():
    cell, settings = load_cell(), load_link().mock
    servo = ServoModel(cell, settings)
    beyond = cell.neutral.copy()
    beyond[3] = cell.upper[3] + 2e-6
    assert servo.set_reference(beyond, np.zeros(7)) == "joint 3: reference beyond the joint limit"
    stopped = servo.position.copy()
    for _ in range(10):
        assert servo.step() is None
    assert np.array_equal(servo.position, stopped) and not servo.velocity.any()
    assert servo.set_reference(cell.neutral, np.zeros(7)) == servo.fault
    servo.reset(cell.neutral)
    assert servo.fault is None and servo.max_jump == 0.0 and servo.max_tracking_error == 0.0


@pytest.mark.parametrize("axis", range(7))
def test_each_reference_check_trips_just_past_its_bound_and_not_at_it(axis):
    """The working limits with their micrometre of rounding, the speed and acceleration
    tolerance and the jump threshold (more room after cycles without a reference): just
    inside passes, just past trips, naming the axis."""
    cell, settings = load_cell(), load_link().mock
    tol, cycle = settings.speed_tolerance, settings.cycle
    v, a = cell.axes[axis].speed, cell.axes[axis].acceleration
    name = _AXES[axis]
    for limit, sign in ((cell.upper[axis], 1.0), (cell.lower[axis], -1.0)):
        for over, fault in ((0.9e-6, None), (1.1e-6, f"{name}: reference beyond the joint limit")):
            servo = ServoModel(cell, settings)
            servo.reset(np.where(np.arange(7) == axis, limit, cell.neutral))
            q = servo.position.copy()
            q[axis] = limit + sign * over
            assert servo.set_reference(q, np.zeros(7)) == fault
    for scale, fault in ((0.999, None), (1.001, f"{name}: speed reference above the axis's maximum")):
        servo = ServoModel(cell, settings)
        speed = np.zeros(7)
        speed[axis] = v * tol * scale
        servo.speed_reference = speed.copy()  # no acceleration asked for
        assert servo.set_reference(servo.position.copy(), speed) == fault
    for scale, fault in ((0.999, None),
                         (1.001, f"{name}: the references ask for more acceleration than the axis has")):
        servo = ServoModel(cell, settings)
        speed = np.zeros(7)
        speed[axis] = a * tol * cycle * scale
        assert servo.set_reference(servo.position.copy(), speed) == fault
    for missed in (0, 3):
        for scale, fault in ((0.999, None), (1.001, f"{name}: jump in the reference")):
            servo = ServoModel(cell, settings)
            for _ in range(missed):
                servo.step()
            q = servo.position.copy()
            jump = v * cycle * settings.max_step_cycles * (missed + 1) * scale
            q[axis] += jump if q[axis] + jump <= cell.upper[axis] else -jump
            assert servo.set_reference(q, np.zeros(7)) == fault
            if fault is None:
                assert servo.max_jump == pytest.approx(jump / (missed + 1), rel=1e-12)
    servo = ServoModel(cell, settings)
    q = servo.position.copy()
    jump = v * cycle * settings.max_step_cycles * 3 * 0.999
    q[axis] += jump if q[axis] + jump <= cell.upper[axis] else -jump
    assert servo.set_reference(q, np.zeros(7), steps=3) is None


def test_hold_brings_the_servo_to_rest_where_it_is():
    """Held while moving (EGM stopped): the reference becomes where the axes are, with no
    speed, and they come to rest there without a fault."""
    cell, settings = load_cell(), load_link().mock
    servo = ServoModel(cell, settings)
    position, speed = cell.neutral.copy(), np.zeros(7)
    for _ in range(100):  # joint 1 speeding up to 0.36 rad/s
        speed[1] += 0.9 * cell.axes[1].acceleration * settings.cycle * 0.5
        position[1] += speed[1] * settings.cycle
        assert servo.set_reference(position.copy(), speed.copy()) is None
        assert servo.step() is None
    assert servo.velocity[1] > 0.1
    servo.hold()
    held = servo.position.copy()
    assert np.array_equal(servo.reference, held) and not servo.speed_reference.any()
    assert servo.speed_reference.shape == (7,)
    for _ in range(1000):
        assert servo.step() is None
    assert servo.fault is None and np.abs(servo.velocity).max() < 1e-3
    assert np.abs(servo.position - held).max() < 0.05


@pytest.mark.parametrize("axis", range(7))
def test_each_reference_bound_itself_is_accepted(axis):
    """Exactly at each bound (the limit plus its micrometre, the speed and acceleration
    tolerance, the jump threshold) a reference is taken."""
    cell, settings = load_cell(), load_link().mock
    tol = settings.speed_tolerance
    servo = ServoModel(cell, settings)
    q = servo.position.copy()
    q[axis] = cell.upper[axis] + 1e-6
    servo.reset(np.where(np.arange(7) == axis, cell.upper[axis], cell.neutral))
    assert servo.set_reference(q, np.zeros(7)) is None
    servo.reset(np.where(np.arange(7) == axis, cell.lower[axis], cell.neutral))
    q[axis] = cell.lower[axis] - 1e-6
    assert servo.set_reference(q, np.zeros(7)) is None
    servo = ServoModel(cell, settings)
    speed = np.zeros(7)
    speed[axis] = servo.v_max[axis] * tol
    servo.speed_reference = speed.copy()
    assert servo.set_reference(servo.position.copy(), speed) is None
    servo = ServoModel(cell, settings)
    speed = servo.a_max * tol * servo.cycle * 1
    assert servo.set_reference(servo.position.copy(), np.where(np.arange(7) == axis, speed, 0.0)) is None
    start = np.where(np.arange(7) == axis, 0.0, cell.neutral)  # 0 is inside every range
    servo.reset(start)
    jump = servo.v_max * servo.cycle * 1 * settings.max_step_cycles
    assert servo.set_reference(np.where(np.arange(7) == axis, jump, start), np.zeros(7)) is None


@pytest.mark.parametrize("axis", [1, 3, 6])
def test_a_lag_beyond_supervision_trips_the_servo_as_the_model_says(axis):
    """A weak position gain and a wide tolerance: references speeding one axis up to 1.4
    times its speed (allowed), the drive saturates at its speed, the lag grows past a tenth
    of a second at full speed and the supervision trips, naming the axis, on the same cycle
    as the documented model."""
    cell = load_cell()
    settings = dataclasses.replace(load_link().mock, position_gain=0.05, speed_tolerance=1.5)
    start = cell.neutral.copy()
    start[axis] = cell.lower[axis] + 0.05
    servo, reference = ServoModel(cell, settings, start), _ReferenceServo(cell, settings, start)
    v, a = cell.axes[axis].speed, cell.axes[axis].acceleration
    position, speed = start.copy(), np.zeros(7)
    fault = None
    for k in range(2000):
        previous = speed[axis]
        speed[axis] = min(1.4 * v, previous + 1.2 * a * settings.cycle)
        position[axis] += 0.5 * (previous + speed[axis]) * settings.cycle
        assert _as_reference_fault(servo.set_reference(position.copy(), speed.copy())) == \
            reference.set_reference(position.copy(), speed.copy())
        fault = servo.step()
        assert _as_reference_fault(fault) == reference.step(), k
        if fault:
            break
    assert fault == f"{_AXES[axis]}: position deviation beyond supervision"
    assert abs(servo.planned[axis] - servo.position[axis]) > 0.1 * v
