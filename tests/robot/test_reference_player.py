"""The bridge's reference player: follows a stream, stops on stale commands and comes back
smoothly, never lets a reference past the limit guard."""

import math

import numpy as np
import pytest

from robot.cell import load_cell
from robot.command_publisher import synthetic_head
from robot.link_config import load_link
from robot.link_messages import ReceivedCommand
from robot.model import RobotModel
from robot.motion_stage import RobotMotionStage
from robot.reference_player import FOLLOWING, HOLDING, ReferencePlayer
from robot.servo_model import ServoModel
from robot.trajectory import JointCommand


@pytest.fixture(scope="module")
def cell():
    return load_cell()


@pytest.fixture(scope="module")
def commands(cell):
    stage = RobotMotionStage(RobotModel(cell))
    stage.reset()
    return [stage.step(k / 60, *synthetic_head(k / 60)).command for k in range(480)]


def _play(cell, commands, seconds, cycle=0.004, gaps=(), arrivals=None, source="a"):
    """Drives a player with ``commands`` arriving at 60 Hz (none during ``gaps``), one
    reference per controller cycle; ``arrivals`` maps a frame to the commands (by number)
    that arrive in its place. Returns the references and the player."""
    player = ReferencePlayer(cell, load_link().bridge, cycle)
    positions, velocities, states = [], [], []
    sent = 0
    for n in range(int(seconds / cycle)):
        now = n * cycle
        while sent < len(commands) and sent / 60 <= now:
            if not any(a <= sent / 60 < b for a, b in gaps):
                for k in (arrivals or {}).get(sent, [sent]):
                    player.add(ReceivedCommand(commands[k], k + 1, 0, source), now)
            sent += 1
        reference = player.next(now, cell.neutral)
        positions.append(reference.positions)
        velocities.append(reference.velocities)
        states.append(reference.state)
    return np.array(positions), np.array(velocities), states, player


def _assert_within_limits(cell, positions, velocities, cycle=0.004):
    v_max = np.array([a.speed for a in cell.axes])
    a_max = np.array([a.acceleration for a in cell.axes])
    assert np.all(positions >= cell.lower) and np.all(positions <= cell.upper)
    assert np.all(np.abs(velocities) <= v_max * 1.02)
    assert np.all(np.abs(np.diff(velocities, axis=0)) / cycle <= a_max * 1.02)


def test_follows_the_stream_with_its_lead(cell, commands):
    positions, velocities, states, player = _play(cell, commands, 6.0)
    assert states[-1] == FOLLOWING and player.counts["limit_stops"] == 0
    _assert_within_limits(cell, positions, velocities)
    # Played 50 ms behind the newest setpoint: the reference at 5 s is the stream near 4.95 s.
    flat = np.vstack([c.positions for c in commands])
    times = np.concatenate([c.t + np.arange(len(c)) * c.cycle for c in commands])
    k = int(5.0 / 0.004)
    nearest = flat[np.argmin(np.abs(times - (5.0 - 0.05 - 0.004)))]
    assert np.abs(positions[k] - nearest).max() < 0.01


def test_stale_commands_stop_the_robot_and_fresh_ones_resume_it(cell, commands):
    positions, velocities, states, player = _play(cell, commands, 8.0, gaps=[(3.0, 4.5)])
    _assert_within_limits(cell, positions, velocities)
    assert player.counts["underruns"] + player.counts["watchdog_stops"] == 1
    stopped = [n for n, s in enumerate(states) if s == HOLDING]
    assert stopped and (stopped[0] * 0.004 - 3.0) < 1.0  # at rest within a second
    assert np.abs(velocities[stopped[0]:stopped[-1]]).max() < 1e-6  # held at rest
    assert states[-1] in ("resuming", FOLLOWING)
    assert np.abs(velocities[-1]).max() > 1e-3  # moving again


def test_a_controller_on_4_032_ms_keeps_the_lead(cell, commands):
    positions, velocities, states, player = _play(cell, commands, 7.0, cycle=0.004032)
    assert states[-1] == FOLLOWING and player.counts["underruns"] == 0
    assert player.counts["resyncs"] == 0
    assert abs(player.lead - 0.05) < 0.02
    _assert_within_limits(cell, positions, velocities, cycle=0.004032)


def test_a_command_beyond_a_limit_never_becomes_a_reference(cell, commands):
    bad = commands[:200]
    beyond = bad[-1].positions.copy()
    beyond[:, 2] = cell.upper[2] + 0.2  # joint 2 far past its limit
    bad = [*bad, JointCommand(bad[-1].t + len(bad[-1]) * 0.004, 0.004, beyond,
                              np.zeros_like(beyond), np.zeros_like(beyond))]
    positions, velocities, states, player = _play(cell, bad, 4.0)
    assert player.counts["limit_stops"] >= 1
    _assert_within_limits(cell, positions, velocities)


def test_five_percent_loss_does_not_fault_the_servo(cell, commands):
    """Replies lost on the way to the controller: it keeps the last reference."""
    settings = load_link().mock
    servo = ServoModel(cell, settings)
    positions, velocities, _, _ = _play(cell, commands, 8.0)
    rng = np.random.default_rng(5)
    for p, v in zip(positions, velocities, strict=True):
        if rng.random() >= 0.05:
            assert servo.set_reference(p, v) is None
        assert servo.step() is None
    assert servo.fault is None and servo.max_tracking_error < 0.01


def test_the_servo_faults_on_a_jump_and_beyond_a_limit(cell):
    settings = load_link().mock
    servo = ServoModel(cell, settings)
    jump = cell.neutral.copy()
    jump[1] += 0.2
    assert "jump" in servo.set_reference(jump, np.zeros(7))
    servo = ServoModel(cell, settings)
    beyond = cell.neutral.copy()
    beyond[0] = cell.upper[0] + 0.001
    assert "limit" in servo.set_reference(beyond, np.zeros(7))
    assert servo.fault and servo.step() is None  # stays down until reset
    servo.reset(cell.neutral)
    assert servo.fault is None and math.isfinite(servo.position[0])


@pytest.mark.parametrize("arrivals", [{150: []}, {150: [151], 151: [150]}, {150: [150, 150]}],
                         ids=["lost", "swapped", "duplicated"])
def test_a_lost_swapped_or_duplicated_command_costs_nothing(cell, commands, arrivals):
    """The publisher's numbering: a gap is bridged, a late or repeated command dropped and
    counted; playback neither leaves the stream nor chases the stale points."""
    clean, *_ = _play(cell, commands, 4.0)
    positions, velocities, states, player = _play(cell, commands, 4.0, arrivals=arrivals)
    _assert_within_limits(cell, positions, velocities)
    first = states.index(FOLLOWING)
    assert set(states[first:]) == {FOLLOWING}
    assert np.abs(positions - clean).max() < 2e-3  # [m, rad]: the bridged frame only
    lost = sum(1 for k in arrivals if not arrivals[k] or arrivals[k][0] > k)
    assert player.counts["commands_lost"] == lost
    assert player.counts["commands_late"] == (0 if arrivals == {150: []} else 1)


def test_an_absurd_stream_is_refused_by_the_guards_not_by_an_exception(cell, commands):
    """A new stream whose setpoints lie 1e8 rad away: the jerk-limited join cannot be
    planned, the player brakes instead and every reference stays inside the limits."""
    absurd = []
    for command in commands[200:260]:
        positions = command.positions.copy()
        positions[:, 1] = 1e8
        absurd.append(JointCommand(command.t, command.cycle, positions, command.velocities,
                                   command.accelerations))
    player = ReferencePlayer(cell, load_link().bridge, 0.004)
    references, n = [], 0
    for k in range(260):
        command, source = (commands[k], "a") if k < 200 else (absurd[k - 200], "b")
        player.add(ReceivedCommand(command, k + 1, 0, source), k / 60)
        while n * 0.004 < (k + 1) / 60:
            references.append(player.next(n * 0.004, cell.neutral))
            n += 1
    positions = np.array([r.positions for r in references])
    velocities = np.array([r.velocities for r in references])
    _assert_within_limits(cell, positions, velocities)
    assert player.counts["ruckig_errors"] + player.counts["limit_stops"] >= 1


def test_a_publisher_numbering_again_from_one_is_a_new_stream_not_late(cell, commands):
    """Numbers far below the newest taken (SEQ_RESTART) are a publisher that started again
    under the same name: taken. Numbers just below are late."""
    player = ReferencePlayer(cell, load_link().bridge, 0.004)
    for k in range(10):
        assert player.add(ReceivedCommand(commands[k], 2000 + k, 0, "a"), k / 60)
    assert not player.add(ReceivedCommand(commands[10], 1500, 0, "a"), 10 / 60)
    assert player.counts["commands_late"] == 1
    assert player.add(ReceivedCommand(commands[0], 1, 0, "a"), 11 / 60)
    assert player.add(ReceivedCommand(commands[1], 2, 0, "a"), 12 / 60)
