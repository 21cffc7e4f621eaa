"""The joint-space MPC core: still when nothing happens, the onset of a surge felt at once,
limits kept on hostile input, the trajectory limiter's stop point kept clear, a failed solve
braking, and the solvers agreeing."""

import math
from dataclasses import replace

import numpy as np
import pytest

from aircraft.flight_model import FRAME_DT, InitialCondition
from aircraft.mock_model import MockFlightModel, MotionScript
from aircraft.units import G0
from pipeline.cueing.config import load_config
from pipeline.cueing.vestibular import DEFAULT_VESTIBULAR, VestibularModel
from pipeline.mpc.plans import shifted
from pipeline.mpc.problem import PLAN_ACCELERATION, JointSpaceMpc
from pipeline.mpc.solvers import SOLVERS
from robot.cell import load_cell
from robot.model.collision import CollisionFilter
from robot.model.head_motion import head_motion
from robot.model.kinematics import RobotModel
from robot.motion.stage import RobotMotionStage
from robot.motion.trajectory import LIMIT_SHARE
from robot.speed_window import stopping_offset

PARAMS = replace(load_config().mpc, deadline_s=None)  # offline: no deadline
IC = InitialCondition(lat=0.7778, lon=0.4551, terrain_msl=95.7, heading=1.4655,
                      alt_agl=300.0, airspeed=50.0, ground=False)


@pytest.fixture(scope="module")
def model():
    return RobotModel(load_cell())


def _samples(motion, seconds):
    flight = MockFlightModel(MotionScript(motion))
    out = [flight.start(IC)]
    out += [flight.step(flight.trim_controls()) for _ in range(int(seconds * 60))]
    return out


def _u(s):
    """The aircraft pilot's vestibular input of a sample: f less the 1 g of rest, rates."""
    return np.array((s.fx, s.fy, s.fz + G0, s.p, s.q, s.r))


def _fly(model, samples, **kwargs):
    mpc = JointSpaceMpc(model, PARAMS, **kwargs)
    mpc.reset(model.cell.neutral, _u(samples[0]))
    return mpc, [mpc.step(_u(s)) for s in samples[1:]]


def _level(t):
    return (0.0, 0.0, -G0), (0.0, 0.0, 0.0)


def test_level_flight_keeps_the_robot_still(model):
    mpc, frames = _fly(model, _samples(_level, 2))
    q = np.array([f.positions for f in frames])
    assert np.abs(q - model.cell.neutral).max() < 1e-6 and mpc.failures == 0


def test_a_surge_step_is_felt_at_once_and_in_its_direction(model):
    """1.5 m/s² of surge from 1 s on: the head motion differenced from the targets, through
    the otolith model, exceeds the surge threshold forward within 0.3 s of the step, and never
    backward."""
    samples = _samples(lambda t: ((1.5 if t >= 1.0 else 0.0, 0.0, -G0), (0.0, 0.0, 0.0)), 4)
    mpc, frames = _fly(model, samples)
    q = np.vstack([model.cell.neutral, model.cell.neutral, [f.positions for f in frames]])
    t = np.arange(len(q)) * FRAME_DT
    motion = head_motion(model, t, q)
    vestibular = VestibularModel(DEFAULT_VESTIBULAR, FRAME_DT)
    u = np.hstack([motion.specific_force + np.array((0.0, 0.0, G0)), motion.body_rates])
    vestibular.reset(u[0])
    surge = vestibular.run(u)[:, 0]
    threshold = DEFAULT_VESTIBULAR.thresholds[0]
    felt = motion.t[surge > threshold]
    assert len(felt) and 1.0 <= felt[0] <= 1.3
    assert surge.min() > -threshold
    assert mpc.failures == 0


def test_hostile_input_keeps_every_axis_inside_its_limits(model):
    """Six seconds of 4 g in every direction and 3 rad/s rates switching each second, then
    level flight: every target inside the working limits, the targets' own velocity and
    acceleration inside the cell's, and the solves that failed (no solution near a limit)
    fewer than one in twenty, each counted."""
    def hostile(t):
        s = 1.0 if int(t) % 2 == 0 else -1.0
        return (s * 4 * G0, -s * 4 * G0, -G0 + s * 3 * G0), (3.0 * s, -3.0 * s, 3.0 * s)

    samples = _samples(hostile, 6) + _samples(_level, 3)[1:]
    mpc, frames = _fly(model, samples)
    cell = model.cell
    q = np.vstack([cell.neutral, [f.positions for f in frames]])
    assert np.all(q >= cell.lower - 1e-9) and np.all(q <= cell.upper + 1e-9)
    v_max = np.array([a.speed for a in cell.axes])
    a_max = np.array([a.acceleration for a in cell.axes])
    velocity = np.diff(q, axis=0) / FRAME_DT
    assert np.all(np.abs(velocity) <= v_max * 1.001 + 1e-9)
    assert np.all(np.abs(np.diff(velocity, axis=0)) / FRAME_DT <= a_max * (1 + 1e-6) + 1e-9)
    # Every failed solve braked (the problem can lose its solution near a limit).
    assert mpc.failures == sum(not f.solved for f in frames) < len(frames) // 20


def _horizon_and_braking(mpc):
    """Frames of the horizon and of braking from full speed after it."""
    a_min = min(a.acceleration for a in mpc.model.cell.axes)
    v_max = max(a.speed for a in mpc.model.cell.axes)
    return int(np.ceil((sum(mpc.steps) + v_max / a_min) / FRAME_DT)) + 1


def test_a_failed_solve_is_counted_and_the_last_plan_brakes_to_rest(model):
    """Every solve failing from a moving state: each frame counted, the last plan goes on to
    its end and brakes there, and every axis comes to rest inside its limits."""
    def failing(qp, start):
        raise ValueError("no solution")

    samples = _samples(lambda t: ((1.5, 0.0, -G0), (0.0, 0.0, 0.0)), 1)
    mpc, frames = _fly(model, samples)
    moving = np.abs(frames[-1].velocities).max()
    assert moving > 0.01
    mpc.solve = failing
    a_max = np.array([a.acceleration for a in model.cell.axes])
    going_on = np.clip(shifted(mpc.plan, mpc.steps, FRAME_DT)[0], -a_max, a_max)
    horizon = _horizon_and_braking(mpc)
    braked = [mpc.step(_u(samples[-1])) for _ in range(horizon)]
    assert np.allclose(braked[0].accelerations, going_on)  # the plan went on, not a brake
    assert mpc.failures == horizon and not any(f.solved for f in braked)
    assert np.abs(braked[-1].velocities).max() < 1e-9
    q = np.array([f.positions for f in braked])
    assert np.all(q >= model.cell.lower) and np.all(q <= model.cell.upper)


def test_the_solvers_agree_on_the_mpc_problem(model):
    samples = _samples(lambda t: ((1.0 * math.sin(2 * t), 0.5, -G0),
                                  (0.1 * math.cos(t), 0.0, 0.05)), 1)
    mpc, _ = _fly(model, samples)
    qp = mpc.last_problem
    start = mpc.last_start
    found = {name: solve(qp, start) for name, solve in SOLVERS.items()}
    best = qp.objective(found["daqp"][0])
    for name, (z, solved) in found.items():
        assert solved, name
        assert qp.violation(z) < 1e-5, name
        assert qp.objective(z) == pytest.approx(best, rel=1e-4, abs=1e-6), name


def test_after_an_adopted_state_a_failed_solve_still_brakes_to_rest(model):
    """A safety layer moved the axes (adopt) and every solve then fails: the plan that goes
    on brakes from the adopted state, not from the one the last plan was made for."""
    def failing(qp, start):
        raise ValueError("no solution")

    samples = _samples(lambda t: ((2.0, 0.0, -G0), (0.0, 0.0, 0.0)), 0.5)
    mpc, frames = _fly(model, samples)
    moved = frames[-1].positions + 0.5 * (frames[-1].positions - frames[-2].positions)
    mpc.adopt(moved, 1.5 * frames[-1].velocities, np.zeros(7))
    mpc.solve = failing
    braked = [mpc.step(_u(samples[-1])) for _ in range(_horizon_and_braking(mpc))]
    assert np.abs(braked[-1].velocities).max() < 1e-9
    q = np.array([f.positions for f in braked])
    assert np.all(q > model.cell.lower) and np.all(q < model.cell.upper)


def _stop_point(cell, frame):
    """Where the trajectory limiter's axes come to rest braking each on its own from the
    state of an MPC frame (the point the robot stage verifies before it passes a frame)."""
    stops = [x + stopping_offset(v, a, LIMIT_SHARE * axis.acceleration, LIMIT_SHARE * axis.jerk)
             for x, v, a, axis in zip(frame.positions, frame.velocities, frame.accelerations,
                                      cell.axes, strict=True)]
    return np.clip(stops, cell.lower, cell.upper)


HELD_DECAYING = replace(PARAMS, identify_s=(0.0,) * 6, trend_s=(0.0,) * 6, neutral_band=0.0,
                        reference_decay_s=(1e6, 1e6, 0.3, 0.3, 0.3, 1e6))
"""The shipped weights with the input held or decaying (no identified forecast, no band):
the MPC that swings the cabin hardest on a heave that comes and goes."""


@pytest.mark.parametrize("params, stop_steps, keeps", [
    (PARAMS, None, True), (HELD_DECAYING, None, True), (HELD_DECAYING, 0, False)])
def test_the_plan_keeps_the_limiters_stop_point_clear(model, params, stop_steps, keeps):
    """Heave of ±4 m/s² for a second each: the arm swings the cabin at full speed past the
    track, where each axis braking on its own would take it inside the robot stage's
    clearance. With the stop-point rows no frame's stop point comes inside it; without them
    (the control, with the prediction that swings hardest) some do."""
    def heave(t):
        return (0.0, 0.0, -G0 + (4.0 if 1 < t < 2 else -4.0 if 2 < t < 3 else 0.0)), (0, 0, 0)

    mpc = JointSpaceMpc(model, params, collision=CollisionFilter(model))
    if stop_steps is not None:
        mpc.clearance.stop_steps = stop_steps
    samples = _samples(heave, 4)
    mpc.reset(model.cell.neutral, _u(samples[0]))
    check = CollisionFilter(model, clearances=(RobotMotionStage.PREDICTION_CLEARANCE,))
    unsafe = sum(not check.safe(_stop_point(model.cell, mpc.step(_u(s))),
                                RobotMotionStage.PREDICTION_CLEARANCE) for s in samples[1:])
    assert (unsafe == 0) == keeps, unsafe


def test_every_plan_ends_where_each_axis_can_still_brake_to_rest_inside_its_limits(model):
    """Surge, sway and heave held at 3 m/s² and a roll rate held: the axes run toward their
    limits, and at the end of every solved plan the trajectory limiter's stop point of each
    axis (braking from the end's speed and acceleration, the robot stage's definition) lies
    inside its working range; the horizon does not end at rest."""
    def sustained(t):
        return (3.0, -3.0, -G0 + 3.0), (0.3, 0.0, 0.0)

    params = replace(PARAMS, neutral=0.0, terminal=0.0, velocity=0.0)
    mpc = JointSpaceMpc(model, params)
    samples = _samples(sustained, 4)
    mpc.reset(model.cell.neutral, _u(samples[0]))
    cell = model.cell
    a_stop = [LIMIT_SHARE * a.acceleration for a in cell.axes]
    j_stop = [LIMIT_SHARE * a.jerk for a in cell.axes]
    ends_moving = 0
    for s in samples[1:]:
        q, v = mpc.positions.copy(), mpc.velocities.copy()
        frame = mpc.step(_u(s))
        if not frame.solved:
            continue
        for h, a in zip(mpc.steps, mpc.plan, strict=True):
            q, v = q + h * v + 0.5 * h * h * a, v + h * a
        ends_moving += np.abs(v).max() > 0.05
        stop = q + np.array([stopping_offset(*axis) for axis in
                             zip(v, mpc.plan[-1], a_stop, j_stop, strict=True)])
        assert np.all(stop >= cell.lower - 1e-6) and np.all(stop <= cell.upper + 1e-6)
    assert ends_moving > 0  # the horizon's end is not at rest


@pytest.mark.parametrize("band", [0.0, 0.3])
def test_the_neutral_pull_brings_an_axis_back_to_its_band_and_leaves_it_free_inside(model, band):
    """No sensed error counted, the track started 20 % of the way to its upper limit and
    joint 1 at 50 % of the way to its lower: with no band both return to neutral; with a band
    of 30 % the track, inside it, stays where it is, and joint 1 comes back to the band's edge,
    not to neutral."""
    params = replace(PARAMS, sensed=(0.0,) * 6, neutral_band=band)
    cell = model.cell
    q0 = cell.neutral.copy()
    q0[0] += 0.2 * (cell.upper[0] - cell.neutral[0])
    q0[1] -= 0.5 * (cell.neutral[1] - cell.lower[1])
    mpc = JointSpaceMpc(model, params)
    mpc.reset(q0)
    rest = np.array((0.0, 0.0, 0.0, 0.0, 0.0, 0.0))
    for _ in range(int(12 / FRAME_DT)):
        frame = mpc.step(rest)
    q = frame.positions
    edge = cell.neutral[1] - band * (cell.neutral[1] - cell.lower[1])
    if band == 0.0:
        assert np.abs(q[:2] - cell.neutral[:2]).max() < 1e-3
    else:
        assert q[0] == pytest.approx(q0[0], abs=1e-6)
        # back inside the band, near its edge (the pull is decided on the nominal plan, so
        # the axis coasts a little way in), far from neutral
        assert edge - 1e-3 <= q[1] <= edge + 0.1 * (cell.neutral[1] - edge)
    assert mpc.failures == 0


def test_a_plan_is_found_after_a_safety_layer_left_the_axes_accelerating_past_the_plans_box(model):
    """The robot stage passed a frame whose setpoints end at each axis's full acceleration
    (more than a plan may use, and more than a frame's jerk above it): the next solve still
    finds a plan, its first step back inside the plan's acceleration."""
    cell = model.cell
    a_max = np.array([a.acceleration for a in cell.axes])
    mpc = JointSpaceMpc(model, PARAMS)
    level = _u(_samples(_level, 0)[0])
    mpc.reset(cell.neutral, level)
    for sign in (1.0, -1.0):
        mpc.adopt(cell.neutral, np.zeros(7), sign * a_max)
        frame = mpc.step(level)
        assert frame.solved
        assert np.all(np.abs(mpc.plan[0]) <= PLAN_ACCELERATION * a_max + 1e-9)
    assert mpc.failures == 0
