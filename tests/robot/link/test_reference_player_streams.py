"""The reference player at the edges of its rules: which commands make a new stream, where a
stream is joined, how a join brakes near a limit, what a stop that cannot keep the limits
does, and when a stop is at rest. Every case is judged on the references the controller
would be sent (their positions, speeds and their changes) and the player's public counts,
state and lead."""

import dataclasses

import numpy as np
import pytest

from robot.cell import load_cell
from robot.joint_command import JointCommand
from robot.link.command_numbers import SEQ_RESTART, SOURCES
from robot.link.config import load_link
from robot.link.messages import ReceivedCommand
from robot.link.reference_player import (
    FOLLOWING,
    HOLDING,
    RESUMING,
    STOPPING,
    ReferencePlayer,
)

CYCLE = 0.004


@pytest.fixture(scope="module")
def cell():
    return load_cell()


def _player(cell, lockstep=False, **changes):
    settings = dataclasses.replace(load_link().bridge, **{"watchdog": 10.0, **changes})
    return ReferencePlayer(cell, settings, CYCLE, lockstep=lockstep)


def _held(position, t, points=4):
    setpoints = np.repeat(np.asarray(position, float)[None, :], points, axis=0)
    return JointCommand(t, CYCLE, setpoints, np.zeros_like(setpoints), np.zeros_like(setpoints))


def _moving(start, axis, speed, t, t0=0.0, points=4):
    """``points`` setpoints from ``t`` of ``axis`` moving at ``speed`` from ``start`` at t0."""
    times = t + CYCLE * np.arange(points)
    setpoints = np.repeat(np.asarray(start, float)[None, :], points, axis=0)
    setpoints[:, axis] += speed * (times - t0)
    velocities = np.zeros_like(setpoints)
    velocities[:, axis] = speed
    return JointCommand(t, CYCLE, setpoints, velocities, np.zeros_like(setpoints))


def _add(player, command, seq, source="a", now=0.0):
    return player.add(ReceivedCommand(command, seq, 0, source), now)


def _run(player, cycles, start=0, feedback=None):
    return [player.next((start + n) * CYCLE, feedback) for n in range(cycles)]


def _assert_smooth(cell, references):
    """Inside the working limits, at most full speed, speed changing at most at full
    acceleration (2 % for the guard's tolerance)."""
    positions = np.array([r.positions for r in references])
    velocities = np.array([r.velocities for r in references])
    v_max = np.array([a.speed for a in cell.axes])
    a_max = np.array([a.acceleration for a in cell.axes])
    assert np.all(positions >= cell.lower) and np.all(positions <= cell.upper)
    assert np.all(np.abs(velocities) <= v_max * 1.02)
    assert np.all(np.abs(np.diff(velocities, axis=0)) / CYCLE <= a_max * 1.02)


# -- which commands make a new stream -------------------------------------------------------

def test_a_clock_jump_of_three_cycles_is_a_new_stream_and_two_are_not(cell):
    """Setpoints more than 2.5 cycles after the newest (nothing lost in the numbering) are
    a new stream, joined afresh (no lead until it has its own); two cycles on extend it."""
    player = _player(cell, lockstep=True)
    for k in range(5):
        _add(player, _held(cell.neutral, k * 4 * CYCLE), k + 1)
    _run(player, 3, feedback=cell.neutral)
    newest = 4 * 4 * CYCLE + 3 * CYCLE
    lead = player.lead
    assert lead > 0
    _add(player, _held(cell.neutral, newest + 2 * CYCLE), 6)
    assert player.lead == pytest.approx(lead + 5 * CYCLE)  # extended: 2 gap + 3 new cycles
    newest += 2 * CYCLE + 3 * CYCLE
    _add(player, _held(cell.neutral, newest + 3 * CYCLE), 7)
    assert player.state == RESUMING and player.lead == 0.0


def test_a_gap_one_lost_command_explains_is_bridged_and_a_longer_one_is_not(cell):
    """#3 lost: setpoints one command-span (16 ms) later than the 2.5-cycle rule allows are
    bridged; 40 ms later, more than one lost command explains, is a new stream."""
    for late, bridged in ((0.016, True), (0.040, False)):
        player = _player(cell, lockstep=True)
        for k in range(2):
            _add(player, _held(cell.neutral, k * 4 * CYCLE), k + 1)
        _run(player, 2, feedback=cell.neutral)
        newest = 4 * CYCLE + 3 * CYCLE
        _add(player, _held(cell.neutral, newest + 2 * CYCLE + late - 0.001), 4)
        assert player.counts["commands_lost"] == 1
        assert (player.lead > 0) is bridged


def test_a_publisher_whose_clock_starts_again_is_joined_where_it_now_is(cell):
    """The same publisher, numbering on, its clock back at zero after 1 s, holding 0.05 rad
    further on joint 1: a new stream, joined smoothly; the player does not run dry
    waiting for setpoints newer than the old clock."""
    player = _player(cell, lead=0.02)
    references, seq = [], 0
    there = cell.neutral.copy()
    there[1] += 0.05
    for n in range(500):
        now = n * CYCLE
        if n % 4 == 0:
            seq += 1
            command = _held(cell.neutral, now) if n < 250 else _held(there, now - 1.0)
            _add(player, command, seq, now=now)
        references.append(player.next(now, cell.neutral))
    _assert_smooth(cell, references)
    assert player.counts["underruns"] == 0 and player.counts["limit_stops"] == 0
    assert references[-1].positions == pytest.approx(there, abs=1e-6)
    assert player.state == FOLLOWING


def test_a_second_publisher_taking_over_is_joined_smoothly_lead_behind(cell):
    """Following "a" at rest, "b" takes over 0.05 rad away on joint 2: a new stream,
    announced, joined smoothly (no limit stop), followed at the configured lead."""
    player = _player(cell, lead=0.02)
    there = cell.neutral.copy()
    there[2] += 0.05
    references = []
    for n in range(600):
        now = n * CYCLE
        if n % 4 == 0:
            source, position = ("a", cell.neutral) if n < 200 else ("b", there)
            _add(player, _held(position, now), n // 4 + 1, source=source, now=now)
        references.append(player.next(now, cell.neutral))
        if n == 199:
            assert player.state == FOLLOWING
        if n == 204:  # b's second command: 28 ms of setpoints, enough for the lead
            joined = player.lead
    _assert_smooth(cell, references)
    assert "new command stream from b" in player.events
    states = [r.state for r in references[200:]]
    assert states[0] == RESUMING and states[-1] == FOLLOWING
    assert player.counts["limit_stops"] == 0 and player.counts["underruns"] == 0
    assert references[-1].positions == pytest.approx(there, abs=1e-6)
    # Joined lead behind its newest setpoint; the first cycle played since.
    assert joined == pytest.approx(0.02 - CYCLE, abs=1e-5)  # the rate trim: < 0.5 %


def test_in_lockstep_a_new_stream_is_played_from_its_first_setpoint(cell):
    player = _player(cell, lockstep=True)
    for k in range(3):
        _add(player, _held(cell.neutral, k * 4 * CYCLE), k + 1)
    _run(player, 6, feedback=cell.neutral)
    first = 1.0
    for k in range(2):
        _add(player, _held(cell.neutral, first + k * 4 * CYCLE), k + 1, source="b")
    player.next(6 * CYCLE, None)
    assert player.lead == pytest.approx(7 * CYCLE)  # the first setpoint is this cycle's


def test_the_numbering_rules_at_their_bounds(cell):
    """SEQ_RESTART below the newest is a restart, one less is late; a publisher heard from
    again is remembered afresh; a lost count is only taken within one publisher's stream."""
    player = _player(cell)
    assert _add(player, _held(cell.neutral, 0.0), 1500)
    assert not _add(player, _held(cell.neutral, 0.016), 1500 - SEQ_RESTART + 1)
    assert _add(player, _held(cell.neutral, 0.032), 1500 - SEQ_RESTART)
    assert player.counts["commands_late"] == 1

    player = _player(cell)
    for s in range(SOURCES):
        _add(player, _held(cell.neutral, 0.0), 10, source=f"p{s}")
    _add(player, _held(cell.neutral, 0.016), 11, source="p0")  # p0 heard from again
    _add(player, _held(cell.neutral, 0.032), 10, source="new")  # p1 is now the oldest
    assert not _add(player, _held(cell.neutral, 0.048), 9, source="p0")
    assert _add(player, _held(cell.neutral, 0.064), 9, source="p1")

    player = _player(cell)
    for seq in range(1, 6):
        _add(player, _held(cell.neutral, seq * 0.016), seq, source="a")
    for seq in range(1, 4):
        _add(player, _held(cell.neutral, 0.1 + seq * 0.016), seq, source="b")
    _add(player, _held(cell.neutral, 0.2), 10, source="a")  # back to "a": a new stream
    assert player.counts["commands_lost"] == 0


def test_overlapping_commands_extend_the_stream_without_repeating_a_setpoint(cell):
    """Commands of eight setpoints sent every four cycles (each overlapping the last by
    half): the stream is followed as one, with no stop."""
    player = _player(cell, lockstep=True)
    references = []
    for n in range(400):
        if n % 4 == 0:
            _add(player, _moving(cell.neutral, 1, 0.1, n * CYCLE, points=8), n // 4 + 1)
        references.append(player.next(n * CYCLE, cell.neutral))
    _assert_smooth(cell, references)
    assert player.counts["limit_stops"] == 0 and player.counts["underruns"] == 0
    assert player.counts["ruckig_errors"] == 0


def test_the_bridges_speed_tolerance_is_what_the_player_admits(cell):
    v_max = np.array([a.speed for a in cell.axes])
    player = _player(cell, speed_tolerance=1.05)
    positions = np.repeat(cell.neutral[None, :], 2, axis=0)
    assert player.guard.admits(positions, np.tile(v_max * 1.04, (2, 1))) is None
    assert player.guard.admits(positions, np.tile(v_max * 1.06, (2, 1))) is not None


# -- joins, stops and the limits ---------------------------------------------------------

def _toward_the_limit(cell, switch_room=None):
    """Lockstep: "a" holds joint 3 at neutral for 0.3 s, then speeds it toward its upper
    limit (and on) at 1 rad/s² to 0.3 of its speed; once the room left is
    ``switch_room(player, speed)`` [rad], "b" takes over with a stream at rest 1 mm short of
    the limit. Returns the references and the player."""
    player = _player(cell, lockstep=True, lead=0.02)
    axis, accel = 3, 1.0
    speed = 0.3 * cell.axes[axis].speed

    def a_stream(t):
        t = np.maximum(t - 0.3, 0.0)
        t1 = speed / accel
        position = np.where(t < t1, 0.5 * accel * t**2, 0.5 * accel * t1**2 + speed * (t - t1))
        return position, np.where(t < t1, accel * t, speed)

    room = -1.0 if switch_room is None else switch_room(player, speed)
    references, switched = [], False
    for n in range(1500):
        if not switched and n % 4 == 0:
            p, v = a_stream(n * CYCLE + CYCLE * np.arange(4))
            setpoints = np.repeat(cell.neutral[None, :], 4, axis=0)
            velocities = np.zeros_like(setpoints)
            setpoints[:, axis] += p
            velocities[:, axis] = v
            _add(player, JointCommand(n * CYCLE, CYCLE, setpoints, velocities,
                                      np.zeros_like(setpoints)), n // 4 + 1)
        reference = player.next(n * CYCLE, cell.neutral)
        references.append(reference)
        if not switched and reference.state == FOLLOWING and (
                cell.upper[axis] - reference.positions[axis] <= room):
            switched = True
            target = reference.positions.copy()
            target[axis] = cell.upper[axis] - 0.001
            for k in range(200):
                _add(player, _held(target, n * CYCLE + k * 4 * CYCLE), k + 1, source="b")
    assert switched is (switch_room is not None)
    return references, player


def test_a_join_heading_for_a_limit_slows_in_time_without_a_limit_stop(cell):
    """"b" takes over when joint 3 has just its stopping distance (and 2 mm) left to its
    limit, at 0.3 of its speed: the join toward "b" slows the axis in time, keeps every
    limit, and no stop is needed."""
    def room(player, speed):
        speeds = np.zeros(7)
        speeds[3] = speed
        return player.guard.stopping_distance(speeds, np.zeros(7))[3] + 0.002

    references, player = _toward_the_limit(cell, room)
    _assert_smooth(cell, references)
    assert player.counts["limit_stops"] == 0 and player.counts["braking_faults"] == 0
    assert player.counts["ruckig_errors"] == 0
    assert max(r.positions[3] for r in references) < cell.upper[3]


def test_a_stop_that_cannot_keep_a_limit_is_sent_clipped_and_counted_each_cycle(cell):
    """Stopping with joint 1 at 0.9 of its speed 2 cm short of its limit (a reference made
    without the planner after a failure): the stop cannot end before the limit, so each of
    its references is clipped to the working limits and counted as a braking fault, one a
    cycle, the first recorded as an event; a stop from where it can stop is not counted."""
    player = _player(cell, lockstep=True)
    player.next(0.0, cell.neutral)
    player.fail("a test")
    position, velocity = cell.neutral.copy(), np.zeros(7)
    position[1], velocity[1] = cell.upper[1] - 0.02, 0.9 * cell.axes[1].speed
    player.brake_from(position, velocity)
    faults, references = [], []
    for n in range(400):
        references.append(player.next(n * CYCLE, None))
        faults.append(player.counts["braking_faults"])
        if faults[-1] == 1 and len(faults) == 1 or (faults[-1] == 1 and faults[-2] == 0):
            assert player.events[-1].startswith("limit guard on a stop (sent clipped): ")
    assert set(np.diff([0] + faults)) <= {0, 1} and faults[-1] >= 2
    assert sum(e.startswith("limit guard on a stop") for e in player.events) == 1
    positions = np.array([r.positions for r in references])
    assert np.all(positions <= cell.upper) and np.all(positions >= cell.lower)
    assert positions[:, 1].max() == cell.upper[1]  # clipped there
    assert player.counts["limit_stops"] == 0 and references[-1].state == HOLDING

    player = _player(cell, lockstep=True)
    player.next(0.0, cell.neutral)
    player.fail("a test")
    velocity[1] = 0.3 * cell.axes[1].speed
    position[1] = cell.neutral[1]
    player.brake_from(position, velocity)
    _run(player, 200)
    assert player.counts["braking_faults"] == 0 and player.state == HOLDING


def test_a_limit_stop_says_which_limit(cell):
    """The stream followed on joint 3 runs on into its upper limit: stopped by the limit
    guard (counted once), the event naming it, every reference inside the limits."""
    references, player = _toward_the_limit(cell)
    _assert_smooth(cell, references)
    assert player.counts["limit_stops"] == 1
    stops = [e for e in player.events if e.startswith("stopping: ")]
    assert stops == [stops[0]] and stops[0].startswith("stopping: limit guard: ")


def test_a_stop_holds_only_once_at_rest(cell):
    """Following joint 2 at 0.3 rad/s in either direction, the buffer runs dry: the
    stop sheds its speed within the acceleration limit and declares itself holding only at
    rest (the speed of its last cycles nil); twice, counted twice, with no Ruckig error."""
    player = _player(cell, lead=0.02, watchdog=0.1)
    references, seq, start = [], 0, 0
    for speed in (0.3, -0.3):
        for n in range(start, start + 250):
            now = n * CYCLE
            if n % 4 == 0 and n < start + 150:
                seq += 1
                _add(player, _moving(cell.neutral, 2, speed, now, t0=start * CYCLE), seq, now=now)
            references.append(player.next(now, cell.neutral))
        start += 400
        for n in range(start - 150, start):
            references.append(player.next(n * CYCLE, None))
    _assert_smooth(cell, references)
    states = [r.state for r in references]
    for k in (i for i in range(1, len(states)) if states[i] == HOLDING != states[i - 1]):
        assert states[k - 1] == STOPPING
        moved = np.abs(references[k].positions - references[k - 2].positions).max()
        assert moved < 1e-8 and not references[k].velocities.any()
    assert states.count(HOLDING) > 0 and player.counts["underruns"] == 2
    assert player.counts["ruckig_errors"] == 0


def test_when_the_planner_fails_the_stop_brakes_at_full_deceleration(cell):
    """Ruckig raising on every cycle of a stop from 0.3 rad/s: each cycle is counted and
    made without it, the speed falling by the full deceleration a cycle."""
    player = _player(cell, lead=0.02, watchdog=0.1)
    for n in range(200):
        if n % 4 == 0 and n < 150:
            _add(player, _moving(cell.neutral, 2, 0.3, n * CYCLE), n // 4 + 1, now=n * CYCLE)
        reference = player.next(n * CYCLE, cell.neutral)
        if reference.state == STOPPING:
            break
    assert reference.state == STOPPING

    class Failing:
        def update(self, inp, out):
            raise RuntimeError("no profile")

    player._otg = Failing()
    speeds = [reference.velocities[2]] + [player.next(0.0, None).velocities[2] for _ in range(5)]
    decel = cell.axes[2].acceleration * CYCLE
    assert np.diff(speeds) == pytest.approx([-decel] * 5)
    assert player.counts["ruckig_errors"] == 5


# -- after a stop, fresh commands are joined on their own -----------------------------------

@pytest.mark.parametrize("stop", ["underruns", "watchdog_stops"])
def test_after_a_stop_on_stale_or_missing_commands_a_stream_needs_its_own_lead(cell, stop):
    """The stream ends (the buffer runs dry, or the commands go stale with setpoints still
    buffered) and the player stops and rests. The publisher then goes on where its clock
    left off: the setpoints buffered before the stop are not counted toward the lead, so the
    stream is joined only once the fresh ones span it."""
    # The underrun leaves the last setpoint played in the buffer: a lead of 3.9 cycles needs two
    # fresh commands (3 then 7 cycles), one with that setpoint (4 cycles).
    lead, watchdog = (0.0155, 10.0) if stop == "underruns" else (0.15, 0.1)
    player = _player(cell, lead=lead, watchdog=watchdog)
    # A command a cycle (one setpoint) for the short lead, a command of four every four
    # cycles for the long one: the buffer never runs dry while they come.
    per = 1 if stop == "underruns" else 4
    seq, t = 0, 0.0
    for n in range(150):
        now = n * CYCLE
        if n % per == 0:
            seq += 1
            _add(player, _held(cell.neutral, t, points=per), seq, now=now)
            t += per * CYCLE
        player.next(now, cell.neutral)
    for n in range(150, 400):
        player.next(n * CYCLE, None)
    assert player.state == HOLDING and player.counts[stop] == 1
    now = 400 * CYCLE
    # Commands of 4 setpoints to span the lead: (4 n - 1) cycles from the first to the last.
    needed = int(np.ceil((lead / CYCLE + 1) / 4 - 1e-9))
    for k in range(needed):
        assert player.state == HOLDING, f"joined after {k} fresh command(s)"
        seq += 1
        _add(player, _held(cell.neutral, t), seq, now=now)
        t += 4 * CYCLE
        player.next(now, None)
        now += CYCLE
    assert player.state in (RESUMING, FOLLOWING)


def test_a_stream_is_joined_as_soon_as_it_spans_the_lead(cell):
    """lead 26 ms, commands of four 4 ms setpoints (12 ms each): one command is not enough,
    two (28 ms from the first setpoint to the last) are."""
    player = _player(cell, lead=0.026)
    _add(player, _held(cell.neutral, 0.0), 1)
    assert player.next(0.0, cell.neutral).state == "waiting"
    _add(player, _held(cell.neutral, 4 * CYCLE), 2, now=CYCLE)
    assert player.next(CYCLE, None).state in (RESUMING, FOLLOWING)


def test_in_lockstep_a_cycle_is_covered_up_to_the_last_setpoint(cell):
    """One command of four setpoints: its first three cycles are covered (the next setpoint
    is there), the fourth leaves nothing for the cycle after it."""
    player = _player(cell, lockstep=True)
    _add(player, _held(cell.neutral, 0.0), 1)
    covered = []
    for n in range(4):
        player.next(n * CYCLE, cell.neutral)
        covered.append(player.covers_next())
    assert covered == [True, True, True, False]
