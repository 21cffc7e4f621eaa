"""The bridge's reference player: follows a stream, stops on stale commands and comes back
smoothly, never lets a reference past the limit guard."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pipeline.chain.synthetic_publisher import synthetic_head
from robot.cell import load_cell
from robot.joint_command import JointCommand
from robot.link.config import load_link
from robot.link.messages import ReceivedCommand
from robot.link.mock.servo_model import ServoModel
from robot.link.playback import brake
from robot.link.reference_player import (
    FOLLOWING,
    HOLDING,
    RESUME_SPEED,
    RESUMING,
    STOPPING,
    WAITING,
    ReferencePlayer,
)
from robot.model.kinematics import RobotModel
from robot.motion.stage import RobotMotionStage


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


# -- the player's own behaviour, cycle by cycle ----------------------------------------------



def _settings(**changes):
    import dataclasses

    return dataclasses.replace(load_link().bridge, **changes)


def _ramp(cell, t0, frames, speed=0.2, axis=1, cycle=0.004, per=4, start=None):
    """Commands of ``per`` setpoints on a ``cycle`` grid from t0 [s], ``axis`` moving at
    ``speed`` from ``start`` (neutral by default): (command, first setpoint time) pairs."""
    start = cell.neutral if start is None else start
    out = []
    for f in range(frames):
        t = t0 + f * per * cycle
        times = t + cycle * np.arange(per)
        positions = np.repeat(start[None, :], per, axis=0)
        positions[:, axis] += speed * (times - t0)
        velocities = np.zeros_like(positions)
        velocities[:, axis] = speed
        out.append(JointCommand(t, cycle, positions, velocities, np.zeros_like(positions)))
    return out


def test_brake_sheds_full_deceleration_a_cycle_down_to_rest():
    """Per axis: the speed falls by deceleration x cycle a cycle, never past zero, and the
    position moves by the mean of the two speeds."""
    decel = np.array([2.0, 3.0, 1.0, 4.0, 1.0, 1.0, 1.0])
    p, v = np.zeros(7), np.array([0.5, -0.3, 0.002, 0.0, -0.001, 1.0, -1.0])
    for _ in range(400):
        p_next, v_next = brake(p, v, decel, 0.004)
        expected = np.where(np.abs(v) > decel * 0.004, v - np.sign(v) * decel * 0.004, 0.0)
        assert np.allclose(v_next, expected, atol=1e-15)
        assert np.allclose(p_next, p + 0.5 * (v + v_next) * 0.004, atol=1e-15)
        p, v = p_next, v_next
    assert not v.any()


def _hermite_reference(commands):
    from scipy.interpolate import CubicHermiteSpline

    t = np.concatenate([c.t + c.cycle * np.arange(len(c)) for c in commands])
    p = np.vstack([c.positions for c in commands])
    v = np.vstack([c.velocities for c in commands])
    return CubicHermiteSpline(t, p, v, axis=0)


def test_in_lockstep_the_stream_is_played_as_its_hermite_interpolation(cell, commands):
    """On a 4.032 ms controller against the 4 ms command grid, once following, each
    reference is the cubic Hermite interpolation of the setpoints at playback time (scipy's
    spline as the reference), its speed the spline's derivative; playback starts one cycle
    before the first setpoint and advances one cycle a call."""
    cycle = 0.004032
    player = ReferencePlayer(cell, load_link().bridge, cycle, lockstep=True)
    spline = _hermite_reference(commands)
    for k, command in enumerate(commands):
        player.add(ReceivedCommand(command, k + 1, 0, "a"), 0.0)
    t0 = commands[0].t
    compared = 0
    for n in range(1, 1500):
        reference = player.next(1e6, cell.neutral)  # lockstep: the wall clock does not count
        if reference.state == FOLLOWING:
            tau = t0 - cycle + n * cycle
            assert np.allclose(reference.positions, spline(tau), atol=1e-9), n
            assert np.allclose(reference.velocities, spline(tau, 1), atol=1e-7), n
            compared += 1
    assert compared > 1000 and player.rate == 1.0


def test_in_real_time_playback_joins_lead_behind_and_trims_its_rate_within_half_a_percent(
        cell, commands):
    """A stream is joined ``lead`` behind its newest setpoint; a publisher whose clock runs
    3 % fast makes the player speed up, by at most 0.5 %; a burst that puts the stream more
    than ``max_lead`` ahead is joined again (counted) at ``lead``."""
    settings = _settings(lead=0.05, max_lead=0.25, watchdog=0.5)
    player = ReferencePlayer(cell, settings, 0.004)
    assert player.lead == 0.0 and player.last_arrival == -math.inf
    sent, rates = 0, []
    for n in range(1500):
        now = n * 0.004
        while commands[sent].t <= 1.03 * now + 0.06:
            player.add(ReceivedCommand(commands[sent], sent + 1, 0, "a"), now)
            sent += 1
        if n == 0:
            assert player.last_arrival == 0.0
        player.next(now, cell.neutral if n == 0 else None)
        if n == 0:
            assert player.lead == pytest.approx(0.05 - 0.004, abs=1e-9)
        rates.append(player.rate)
    assert max(rates) == pytest.approx(1.005) and min(rates) > 0.999
    assert player.counts["resyncs"] == 0 and player.state == FOLLOWING
    for k in range(sent, sent + 20):  # a third of a second of commands at once
        player.add(ReceivedCommand(commands[k], k + 1, 0, "a"), 6.0)
    player.next(6.0, None)
    assert player.counts["resyncs"] == 1
    assert player.lead == pytest.approx(0.05 - 0.004, abs=1e-9)
    sent += 20
    for k in range(sent, sent + 20):  # and again: counted again
        player.add(ReceivedCommand(commands[k], k + 1, 0, "a"), 6.004)
    player.next(6.004, None)
    assert player.counts["resyncs"] == 2 and player.state in (RESUMING, FOLLOWING)


def _live(player, stream, cycles, until, start=0, cycle=0.004, feedback=None):
    """Real time: each command delivered when the clock reaches its first setpoint, up to
    ``until`` [s]; one reference a cycle (``feedback``: where the controller says the robot
    is). Returns the references and the last delivery."""
    references, sent, last = [], 0, None
    for n in range(start, start + cycles):
        now = n * cycle
        while sent < len(stream) and stream[sent].t <= now and now <= until:
            player.add(ReceivedCommand(stream[sent], sent + 1, 0, "a"), now)
            sent, last = sent + 1, now
        references.append(player.next(now, feedback))
    return references, last


def test_stale_commands_stop_and_rest_then_fresh_ones_rejoin(cell, commands):
    """Watchdog: once commands are older than the watchdog the player stops (counted once,
    its buffer dropped), comes to rest and holds exactly still; fresh commands are joined
    again."""
    # A buffer deeper than the watchdog: the commands go stale before it runs dry.
    settings = _settings(lead=0.15, max_lead=0.3, watchdog=0.1)
    player = ReferencePlayer(cell, settings, 0.004)
    references, last = _live(player, commands, 250, until=0.5, feedback=cell.neutral)
    states = [r.state for r in references]
    stop = states.index(STOPPING)
    assert set(states[:stop]) <= {WAITING, RESUMING, FOLLOWING} and FOLLOWING in states[:stop]
    assert stop * 0.004 - last > 0.1 >= (stop - 1) * 0.004 - last
    assert player.counts["watchdog_stops"] == 1
    age = round((stop * 0.004 - last) * 1000)
    assert f"stopping: watchdog: commands are {age} ms old" in player.events
    more, _ = _live(player, [], 400, until=0.0, start=250)
    assert more[-1].state == HOLDING and player.counts["watchdog_stops"] == 1
    assert not more[-1].velocities.any() and player.covers_next()
    assert np.array_equal(player.next(2.7, None).positions, more[-1].positions)
    fresh = commands[200:240]
    for k, command in enumerate(fresh):
        player.add(ReceivedCommand(command, 300 + k, 0, "a"), 2.7)
    assert player.next(2.7, None).state == RESUMING


def test_a_buffer_that_runs_dry_is_an_underrun_stop(cell):
    player = ReferencePlayer(cell, _settings(lead=0.02, watchdog=10.0), 0.004)
    stream = _ramp(cell, 0.0, 10, speed=0.1)
    for k, command in enumerate(stream):
        player.add(ReceivedCommand(command, k + 1, 0, "a"), 0.0)
    states = [player.next(n * 0.004, cell.neutral).state for n in range(60)]
    assert STOPPING in states and player.counts["underruns"] == 1
    assert player.counts["watchdog_stops"] == 0
    assert any(e.startswith("stopping: the setpoint buffer ran dry") for e in player.events)


def test_a_resuming_join_keeps_to_half_of_each_axis_speed(cell):
    """A stream starting 0.3 rad away on joint 2: the join toward it never uses more than
    RESUME_SPEED of any axis's speed, and it ends on the stream (within 0.2 mrad: a stream
    at constant speed is tracked by the join a little behind, never quite caught up)."""
    player = ReferencePlayer(cell, _settings(lead=0.02, watchdog=10.0), 0.004, lockstep=True)
    start = cell.neutral.copy()
    start[2] += 0.3
    stream = _ramp(cell, 0.0, 500, speed=0.05, axis=2, start=start)
    for k, command in enumerate(stream):
        player.add(ReceivedCommand(command, k + 1, 0, "a"), 0.0)
    v_max = np.array([a.speed for a in cell.axes])
    states, speeds = [], []
    for n in range(1500):
        reference = player.next(n * 0.004, cell.neutral)
        states.append(reference.state)
        if reference.state == RESUMING:
            speeds.append(np.abs(reference.velocities) / v_max)
    assert max(np.max(s) for s in speeds) <= RESUME_SPEED * 1.02
    assert max(np.max(s) for s in speeds) > 0.3 * RESUME_SPEED
    target = player._sample(player._tau)
    assert np.abs(reference.positions - target[0]).max() < 2e-4


def test_fail_brake_from_and_restart(cell, commands):
    """fail: a stop from the last reference (counted), the buffer dropped, fresh commands
    joined again at rest; brake_from: one cycle of full deceleration from what was sent,
    clipped; restart: waiting, and the next reference is the controller's feedback."""
    player = ReferencePlayer(cell, _settings(lead=0.02, watchdog=10.0), 0.004, lockstep=True)
    for k, command in enumerate(commands[:60]):
        player.add(ReceivedCommand(command, k + 1, 0, "a"), 0.0)
    for n in range(80):
        player.next(n * 0.004, cell.neutral)
    player.fail("a test")
    assert player.state == STOPPING and player.counts["failure_stops"] == 1
    assert player.events[-1] == "stopping: a test" and player.covers_next() is not False
    position, velocity = cell.neutral.copy(), np.zeros(7)
    position[0], velocity[0] = cell.upper[0] - 1e-4, 0.5
    braked = player.brake_from(position, velocity)
    a = player.guard.a_max[0]
    assert braked.velocities[0] == pytest.approx(0.5 - a * 0.004)
    assert braked.positions[0] == cell.upper[0]  # clipped to the working limits
    assert np.array_equal(braked.positions[1:], cell.neutral[1:])
    player.restart()
    assert player.state == WAITING and player.events[-1].startswith("controller restarted")
    with pytest.raises(ValueError):
        player.next(1.0, None)
    feedback = cell.neutral + 0.01
    first = player.next(1.0, feedback)
    assert np.array_equal(first.positions, feedback) and not first.velocities.any()


def test_covers_next_and_the_numbering_of_refused_commands(cell, commands):
    player = ReferencePlayer(cell, _settings(lead=0.02, watchdog=10.0), 0.004, lockstep=True)
    assert not player.covers_next()
    player.add(ReceivedCommand(commands[0], 1, 0, "a"), 0.0)
    assert player.covers_next()
    player.next(0.0, cell.neutral)
    assert player.state in (RESUMING, FOLLOWING) and player.covers_next()
    for _ in range(3):
        player.next(0.0, None)
    assert not player.covers_next()  # played to the end of the one command
    # A refused command takes its number: the next is not counted as following a loss.
    player.refused("a", 2)
    assert player.add(ReceivedCommand(commands[2], 3, 0, "a"), 0.0)
    assert player.counts["commands_lost"] == 0
    player.refused("a", 1)  # an older number does not take the memory back
    assert not player.add(ReceivedCommand(commands[1], 2, 0, "a"), 0.0)
    assert player.counts["commands_late"] == 1
    player.refused("b", 7)
    assert not player.add(ReceivedCommand(commands[7], 7, 0, "b"), 0.0)
    assert player.counts["commands_late"] == 2


def test_the_numbering_of_the_sixteen_most_recent_publishers_is_remembered(cell, commands):
    """A late command is recognised from each of the SOURCES publishers heard from most
    recently; the one heard from longest ago is forgotten first."""
    from robot.link.command_numbers import SOURCES

    player = ReferencePlayer(cell, _settings(lead=0.02, watchdog=10.0), 0.004)
    for s in range(SOURCES + 1):
        assert player.add(ReceivedCommand(commands[s], 10, 0, f"p{s}"), 0.0)
    # From the newest down (a late command changes nothing), then the forgotten one.
    late = [not player.add(ReceivedCommand(commands[s], 5, 0, f"p{s}"), 0.0)
            for s in range(SOURCES, -1, -1)]
    assert late == [True] * SOURCES + [False]
    assert player.counts["commands_late"] == SOURCES
    assert any(e == f"new command stream from p{SOURCES}" for e in player.events)


def test_lost_commands_are_counted_and_bridged_and_duplicates_are_late(cell):
    player = ReferencePlayer(cell, _settings(lead=0.02, watchdog=0.1), 0.004, lockstep=True)
    stream = _ramp(cell, 0.0, 20, speed=0.1)
    for seq in (1, 2, 3, 6, 6, 5, 7):
        player.add(ReceivedCommand(stream[seq - 1], seq, 0, "a"), 0.0)
    assert player.counts["commands_lost"] == 2 and player.counts["commands_late"] == 2
    assert player.counts["commands"] == 5
    assert "2 joint command(s) lost before #6: bridged" in player.events
    # Bridged: the setpoints after the gap extend the same stream (no new stream joined).
    assert not any(e.startswith("new command stream") for e in player.events)
    times = [t for t, _, _ in player._stream]
    assert times == sorted(times) and times[-1] == pytest.approx(stream[6].t + 3 * 0.004)
    # A jump of the publisher's clock far beyond the watchdog is a new stream.
    far = _ramp(cell, 5.0, 1, speed=0.1)[0]
    player.add(ReceivedCommand(far, 8, 0, "a"), 0.0)
    assert [t for t, _, _ in player._stream][0] == pytest.approx(5.0)


def test_events_keep_the_last_twenty(cell, commands):
    player = ReferencePlayer(cell, _settings(lead=0.02, watchdog=10.0), 0.004)
    for s in range(30):
        player.add(ReceivedCommand(commands[s], 1, 0, f"p{s}"), 0.0)
    assert len(player.events) == 20 and player.events[-1] == "new command stream from p29"


def test_with_the_cell_model_a_stream_into_the_track_is_stopped_clear_of_it(cell):
    """Joint 3 driven down toward the track in commands that keep every limit: the player's
    clearance guard stops it (counted) and no reference comes inside the margin."""
    from robot.model.collision import CollisionFilter

    model = RobotModel(cell)
    player = ReferencePlayer(cell, _settings(lead=0.02, watchdog=10.0), 0.004, lockstep=True,
                             model=model)
    stream = _ramp(cell, 0.0, 600, speed=0.4, axis=3)
    for k, command in enumerate(stream):
        player.add(ReceivedCommand(command, k + 1, 0, "a"), 0.0)
    references = [player.next(n * 0.004, cell.neutral) for n in range(2000)]
    collision = CollisionFilter(model)
    assert player.counts["clearance_stops"] >= 1 and player.counts["limit_stops"] == 0
    closest = min(collision.clearance(r.positions).distance for r in references[::5])
    assert closest >= collision.margin
    assert any(e.startswith("stopping: clearance guard: ") for e in player.events)
    # Stopped near the track, not before: the stream was followed well clear of it first.
    stop = next(k for k, r in enumerate(references) if r.state == STOPPING)
    assert {r.state for r in references[:stop]} <= {RESUMING, FOLLOWING}
    assert collision.clearance(references[stop].positions).distance < 0.3
    assert abs(references[stop].positions[3] - cell.neutral[3]) > 0.1


@given(seed=st.integers(0, 2**31 - 1),
       kinds=st.lists(st.sampled_from(["smooth", "jump", "beyond", "fast", "stale", "nan"]),
                      min_size=1, max_size=12),
       lockstep=st.booleans())
@settings(max_examples=60, deadline=None)
def test_from_any_stream_every_reference_keeps_the_limits(seed, kinds, lockstep):
    """Any sequence of command bursts (smooth, jumping, beyond the limits, too fast, late
    in time, non-finite), in real time with gaps: every reference the player returns lies
    inside the working limits and within the speed and acceleration the guard allows, and
    passes the guard's own check against the one before."""
    cell = load_cell()
    settings_ = load_link().bridge
    player = ReferencePlayer(cell, settings_, 0.004, lockstep=lockstep)
    rng = np.random.default_rng(seed)
    span = cell.upper - cell.lower
    position = cell.neutral.copy()
    now, seq, previous, following = 0.0, 1, None, 0
    for kind in kinds:
        # A smooth burst is a stream the player can join and follow: setpoints on a 4 ms
        # grid from a little ahead of now, speeding up steadily from rest.
        start_t = now + (0.06 if kind == "smooth" else rng.uniform(-0.05, 0.05))
        push = rng.uniform(-0.3, 0.3, 7) * (kind == "smooth")
        frames = int(rng.integers(5, 60) if kind == "smooth" else rng.integers(1, 20))
        for f in range(frames):
            t = start_t + f * 0.016
            times = 0.004 * np.arange(4)
            velocities = rng.normal(0, 0.5, (4, 7))
            if kind == "smooth":
                elapsed = f * 0.016 + times
                positions = position + 0.5 * np.outer(elapsed**2, push)
                velocities = np.outer(elapsed, push)
                target = positions[-1]
            else:
                if kind == "jump":
                    target = cell.lower + span * rng.uniform(0, 1, 7)
                elif kind == "beyond":
                    target = cell.lower + span * rng.choice([-0.5, 1.5], 7)
                elif kind == "fast":
                    target = position + 0.05 * rng.choice([-1, 1], 7)
                elif kind == "nan":
                    target = np.where(rng.uniform(size=7) < 0.3, np.nan, position)
                else:  # stale: an old timestamp
                    target, t = position, t - 2.0
                positions = np.repeat(np.asarray(target, float)[None, :], 4, axis=0)
            command = JointCommand(t, 0.004, positions, velocities, np.zeros((4, 7)))
            if player.guard.admits(positions, velocities) is None:  # the bridge's admission
                player.add(ReceivedCommand(command, seq, 0, "a"), now)
            seq += 1
            if kind != "smooth" and np.isfinite(target).all() and kind != "beyond":
                position = np.clip(target, cell.lower, cell.upper)
            for _ in range(4):
                reference = player.next(now, cell.neutral)
                p, v = reference.positions, reference.velocities
                assert np.all(p >= cell.lower) and np.all(p <= cell.upper)
                assert np.all(np.abs(v) <= player.guard.v_max)
                if previous is not None and reference.state not in (STOPPING, HOLDING):
                    assert player.guard.check(p, v, *previous) is None
                previous = (p, v)
                following += reference.state == FOLLOWING
                now += 0.004
        if kind == "smooth":
            position = np.clip(target, cell.lower, cell.upper)
        now += rng.choice([0.0, 0.05, 0.3])  # sometimes a silence past the watchdog
