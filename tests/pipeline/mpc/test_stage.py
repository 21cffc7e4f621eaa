"""The MPC as the chain's cueing stage (--algo mpc): its targets go to the robot stage without
IK, its head cue is what those targets do to the head, bad input is guarded as every
algorithm's is, and the known future lets it anticipate."""

import math
from dataclasses import replace

import numpy as np
import pytest

from aircraft.flight_model import FRAME_DT
from aircraft.units import G0
from pipeline.chain.algorithms import make_cueing
from pipeline.chain.motion_chain import MotionChain
from pipeline.cueing.config import load_config
from robot.cell import load_cell
from robot.model.clearance_guard import ClearanceGuard
from robot.model.collision import CollisionFilter
from robot.model.head_motion import head_motion
from robot.model.kinematics import RobotModel
from robot.model.limit_guard import LimitGuard
from robot.motion.stage import RobotMotionStage
from tests.pipeline.mpc.test_problem import _samples


@pytest.fixture(scope="module")
def model():
    return RobotModel(load_cell())


def _surge_and_roll(t):
    return ((1.2 if 1.0 <= t < 2.5 else 0.0, 0.0, -G0),
            (0.15 * math.sin(2 * t) if t >= 1.0 else 0.0, 0.0, 0.0))


def test_the_chain_sends_the_mpc_targets_to_the_robot_without_ik(model):
    samples = _samples(_surge_and_roll, 3)
    chain = MotionChain(make_cueing("mpc", load_config(), model), RobotMotionStage(model))
    frames = [chain.step(s) for s in samples]
    targets = np.array([f.motion.target for f in frames])
    assert np.abs(targets - model.cell.neutral).max() > 0.01  # it moved
    # The robot stage passed the MPC's targets unchanged (nothing near an obstacle) and the
    # setpoints follow them within a few millimetres of head motion.
    chain2 = make_cueing("mpc", load_config(), model)
    series = chain2.run(samples)
    assert np.allclose(series.joints, targets)
    setpoints = np.array([f.motion.command.positions[-1] for f in frames])
    assert np.abs(setpoints - targets).max() < 0.01


def test_the_head_cue_is_what_the_targets_do_to_the_head(model):
    """The cue's specific force and body rates against the head motion differenced from
    the target configurations by an outsider (forward kinematics of the targets)."""
    samples = _samples(_surge_and_roll, 3)
    stage = make_cueing("mpc", load_config(), model)
    series = stage.run(samples)
    motion = head_motion(model, series.t, series.joints)
    # The cue of frame k holds the motion through the frame (its acceleration); the
    # central difference at frame k spans frames k-1..k+1: compare with the frames' mean.
    f_cue = 0.5 * (series.f_simulator[1:-1] + series.f_simulator[2:])
    assert np.abs(motion.specific_force - f_cue).max() < 0.05
    omega_cue = series.omega_simulator[1:-1]
    assert np.abs(motion.body_rates - omega_cue).max() < 0.01
    assert np.abs(motion.displacement - series.position[1:-1]).max() < 1e-9
    assert np.abs(motion.attitude - series.attitude[1:-1]).max() < 1e-9


def test_non_finite_input_is_guarded_and_recorded(model):
    samples = _samples(_surge_and_roll, 3)
    for k in range(100, 110):
        samples[k] = replace(samples[k], fx=float("nan"))
    chain = MotionChain(make_cueing("mpc", load_config(), model), RobotMotionStage(model))
    frames = [chain.step(s) for s in samples]
    assert any(e.kind == "input-rejected" for e in chain.cueing.events)
    positions = np.vstack([f.motion.command.positions for f in frames])
    cell = model.cell
    assert np.isfinite(positions).all()
    assert np.all(positions >= cell.lower) and np.all(positions <= cell.upper)


def test_the_known_future_anticipates_a_step(model):
    """A surge step at 1 s: with the known future the axes move before it, without it not."""
    samples = _samples(lambda t: ((1.5 if t >= 1.0 else 0.0, 0.0, -G0), (0.0, 0.0, 0.0)), 2)
    config = load_config()
    causal = make_cueing("mpc", config, model).run(samples)
    ahead = make_cueing("mpc", config, model, future=samples).run(samples)
    before = causal.t < 1.0 - FRAME_DT / 2
    neutral = model.cell.neutral
    assert np.abs(causal.joints[before] - neutral).max() < 1e-6
    assert np.abs(ahead.joints[before] - neutral).max() > 1e-3


def test_a_target_outside_the_limits_is_clamped_and_recorded(model):
    stage = RobotMotionStage(model)
    q = model.cell.neutral.copy()
    q[2] = model.cell.upper[2] + 1.0
    q[4] = float("nan")
    frame = stage.step_joints(0.0, q)
    cell = model.cell
    assert np.isfinite(frame.target).all()
    assert np.all(frame.target >= cell.lower) and np.all(frame.target <= cell.upper)
    assert frame.target[4] == cell.neutral[4]  # the non-finite axis held
    assert stage.events[0].layer == "target"


def test_hostile_input_through_the_chain_keeps_limits_and_margin(model):
    """Six seconds of 4 g and 3 rad/s switching each second (the MPC alone drives the cabin
    into the floor here), with a burst of non-finite samples: every setpoint the chain sends
    is inside the working limits and keeps the collision margin, and its velocity,
    acceleration and jerk stay within the cell's."""
    def hostile(t):
        s = 1.0 if int(t) % 2 == 0 else -1.0
        return (s * 4 * G0, -s * 4 * G0, -G0 + s * 3 * G0), (3.0 * s, -3.0 * s, 3.0 * s)

    samples = _samples(hostile, 6)
    for k in range(200, 220):
        samples[k] = replace(samples[k], p=float("inf"))
    chain = MotionChain(make_cueing("mpc", load_config(), model), RobotMotionStage(model))
    commands = [chain.step(s).motion.command for s in samples]
    times = [s.t for s in samples]
    positions = np.vstack([c.positions for c in commands])
    cell = model.cell
    assert np.all(positions >= cell.lower) and np.all(positions <= cell.upper)
    check = CollisionFilter(model)
    assert all(check.keeps_margin(q) for q in positions)
    cycle = commands[0].cycle
    velocity = np.diff(positions, axis=0) / cycle
    acceleration = np.diff(velocity, axis=0) / cycle
    jerk = np.diff(acceleration, axis=0) / cycle
    for values, limit in ((velocity, "speed"), (acceleration, "acceleration"), (jerk, "jerk")):
        bound = np.array([getattr(a, limit) for a in cell.axes])
        assert np.all(np.abs(values) <= bound * 1.01 + 1e-9), limit
    assert any(e.kind == "input-rejected" for e in chain.cueing.events)
    # The bridge's own clearance check, reference by reference, refuses nothing the robot
    # stage planned as motion: at most a reference of a frame the stage itself braked in
    # (braking from speed, where the bridge brakes too).
    guard = ClearanceGuard(model, LimitGuard(cell, cycle))
    braked = {e.t for e in chain.robot.events if e.message.endswith("braking")}
    previous, refused = (cell.neutral, np.zeros(7)), set()
    for t, command in zip(times, commands, strict=True):
        for p, v in zip(command.positions, command.velocities, strict=True):
            if guard.check(p, v, *previous) is not None:
                refused.add(t)
            previous = (p, v)
    assert refused <= braked, sorted(refused - braked)


def test_the_known_future_is_each_steps_mean_of_the_inputs_it_covers():
    """A ramp of surge: each step's row is the mean of the conditioned inputs over its
    frames (about the input at its middle), not its first; past the flight's end the last
    input is held."""
    from pipeline.mpc.stage import KnownFuture

    def ramp(t):
        return (0.5 * t, 0.0, -G0), (0.0, 0.0, 0.0)

    samples = _samples(ramp, 3)
    steps = (FRAME_DT, 0.05, 0.5)
    future = KnownFuture(samples, load_config(), steps)
    inputs = future.inputs
    rows = future.at(10)
    assert np.allclose(rows[0], inputs[10])
    assert np.allclose(rows[1], inputs[11:14].mean(axis=0))
    assert np.allclose(rows[2], inputs[14:44].mean(axis=0))
    assert rows[2][0] > inputs[14][0] + 0.2 * 0.5 * 0.4  # well past the step's first input
    end = future.at(len(samples) - 1)
    assert np.allclose(end, inputs[-1])
