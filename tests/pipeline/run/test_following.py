"""How the robot followed its commands: the controller's feedback set on the setpoints' clock,
and the lapses where the robot was not where its commands were."""

import math

import numpy as np
import pytest

from pipeline.cueing.config import load_config
from pipeline.cueing.stage import CueSeries
from pipeline.run.analysis import FlownRun, summarise
from pipeline.run.following import FOLLOWING_TOLERANCE, feedback_track, follow
from robot.cell import load_cell
from robot.link.messages import BridgeStatus, ControllerStatus
from robot.model.kinematics import RobotModel

CYCLE = 0.004
LEAD = 0.05
CLOCKS_APART = 3.2
"""The controller's clock less the flight's [s]: their starts have nothing in common."""
LAG = 0.02
"""The robot's lag behind its setpoints [s]."""
SPEEDS = np.array([1.5, 1.75, 1.75, 1.75, 2.1, 2.1, 3.1])


def _setpoints(seconds: float = 5.0, rest_from: float = math.inf):
    """Setpoints every 4 ms: each axis on a slow chirp (0.2 Hz rising by 0.1 Hz a second)
    drifting by 0.01 a second (never back where it was), at rest from ``rest_from`` [s]."""
    t = CYCLE * np.arange(1, int(seconds / CYCLE) + 1)
    moving = np.minimum(t, rest_from)[:, None]
    q = 0.05 * np.sin(2 * math.pi * (0.2 + 0.05 * moving) * moving + np.arange(7)) + 0.01 * moving
    return t, q


def _feedback(t, q, frozen_from: float = math.inf, until: float = math.inf,
              silent: tuple[float, float] | None = None) -> np.ndarray:
    """The controller's states (controller time, seven axes): the setpoints ``LAG`` late on
    a clock ``CLOCKS_APART`` ahead, from half a second before the first, at rest there;
    the robot stopped from ``frozen_from``, the states ending at ``until`` and none in the
    ``silent`` span (flight time [s])."""
    s = np.arange(t[0] - 0.5, min(t[-1] + 0.5, until), CYCLE)
    positions = np.column_stack([np.interp(np.minimum(s - LAG, frozen_from), t, q[:, a])
                                 for a in range(7)])
    keep = np.ones(len(s), dtype=bool)
    if silent is not None:
        keep &= (s < silent[0]) | (s > silent[1])
    return np.column_stack([s + CLOCKS_APART, positions])[keep]


def test_a_robot_that_follows_late_has_no_lapse_and_its_clock_is_found():
    """Stamped with jitter (one state sent 1.8 cycles after the last, the next on time) and
    two states lost on the way: no lapse; the offset between the clocks, the lag in it."""
    t, q = _setpoints()
    rows = _feedback(t, q)
    rows[300, 0] += 0.8 * CYCLE
    rows[:, 0] += np.random.default_rng(1).uniform(0, 1e-4, len(rows))
    rows = np.delete(rows, [700, 701], axis=0)
    following = follow(feedback_track(rows), t, q, SPEEDS, LEAD)
    assert following.lapses == () and following.failure == ""
    assert following.offset_s == pytest.approx(CLOCKS_APART + LAG, abs=CYCLE)
    assert "followed its setpoints throughout" in following.describe()


def test_a_robot_that_stops_is_a_lapse_from_where_it_stopped_to_the_end():
    t, q = _setpoints()
    following = follow(feedback_track(_feedback(t, q, frozen_from=2.0)), t, q, SPEEDS, LEAD)
    (lapse,) = following.lapses
    assert 2.0 < lapse.start_s < 2.0 + LEAD
    assert following.to_end(lapse)
    assert lapse.duration_s == pytest.approx(t[-1] + CYCLE - lapse.start_s)  # each a cycle
    assert lapse.deviation > FOLLOWING_TOLERANCE
    assert following.failure == (
        "the robot stopped following its commands for longer than the 50 ms lead 1 time(s), "
        f"{lapse.duration_s:.2f} s in all, the first at t={lapse.start_s:.2f} s")
    assert "(to the end of the run)" in lapse.describe(until_end=True)


def test_a_robot_at_rest_where_its_commands_rest_follows_them():
    t, q = _setpoints(rest_from=2.0)
    following = follow(feedback_track(_feedback(t, q, frozen_from=2.0)), t, q, SPEEDS, LEAD)
    assert following.lapses == ()


def test_a_short_stall_within_the_lead_is_not_a_lapse():
    """The robot held for less than the lead, then where its commands are: followed."""
    t, q = _setpoints()
    rows = _feedback(t, q)
    stall = (rows[:, 0] - CLOCKS_APART > 2.0) & (rows[:, 0] - CLOCKS_APART < 2.03)
    rows[stall, 1:] = rows[np.argmax(stall), 1:]
    assert follow(feedback_track(rows), t, q, SPEEDS, LEAD).lapses == ()


def test_feedback_that_falls_silent_or_ends_is_a_lapse_of_nothing_reported():
    t, q = _setpoints()
    rows = _feedback(t, q, until=4.0, silent=(2.0, 2.3))
    following = follow(feedback_track(rows), t, q, SPEEDS, LEAD)
    gap, end = following.lapses
    assert 1.9 < gap.start_s < 2.1 and 0.2 < gap.silent_s <= gap.duration_s < 0.4
    assert "the controller reported nothing for" in gap.describe()
    assert following.to_end(end) and 3.9 < end.start_s < 4.0 and end.silent_s > 0.9
    assert "the controller reported nothing" in end.describe()
    (nothing,) = follow(None, t, q, SPEEDS, LEAD).lapses
    assert nothing.deviation is None and nothing.silent_s == nothing.duration_s


@pytest.mark.jsbsim
def test_a_summary_calls_delivered_what_the_feedback_did():
    """Three seconds of a final through the chain in this process, the controller's feedback
    its setpoints five cycles late, frozen from 1.5 s: the summary's delivered motion is the
    feedback's (the head falls behind the cue), the setpoints' figure beside it is what they
    asked for, and the lapse fails the run."""
    from aircraft.flight import fly
    from aircraft.jsbsim_model import JSBSimFlightModel
    from aircraft.scenario import load_scenario
    from pipeline.chain.motion_chain import MotionChain
    from pipeline.cueing.washouts.registry import make_stage
    from robot.motion.stage import RobotMotionStage

    cell, config = load_cell(), load_config()
    model = RobotModel(cell)
    chain = MotionChain(make_stage("optimal", config), RobotMotionStage(model))
    frames = []
    fly(load_scenario("landing-2a"), JSBSimFlightModel, until=3.0,
        on_frame=lambda sample, _phase: frames.append(chain.step(sample)))
    t = np.concatenate([f.motion.command.t + CYCLE * np.arange(len(f.motion.command))
                        for f in frames])
    q = np.vstack([f.motion.command.positions for f in frames])
    rows = np.column_stack([t + 5 * CYCLE, q])
    rows[rows[:, 0] > 1.5, 1:] = rows[np.searchsorted(rows[:, 0], 1.5), 1:]

    def summary(feedback, realtime=False):
        flown = FlownRun("landing-2a", "optimal", 1, realtime, frames,
                         CueSeries.of([f.cue for f in frames], chain.cueing.events),
                         np.full(len(frames) - 1, 1e-3), BridgeStatus(),
                         ControllerStatus(mci_state="running", motors_on=True), 0, 0, feedback,
                         LEAD, max_lead_s=0.25)
        return summarise(flown, config, cell, model)

    # Played as a real-time playback does, its lag wandering in the lead band (20-180 ms):
    # followed in a real-time run; offline, where the lag holds, that is a lapse.
    s = np.arange(t[0], t[-1], CYCLE)
    lag = 0.1 + 0.08 * np.sin(2 * np.pi * 0.5 * s)
    wandering = np.column_stack([s, *(np.interp(s - lag, t, q[:, a]) for a in range(7))])
    assert summary(wandering, realtime=True).failures == []
    assert summary(wandering).following.lapses != ()

    frozen, followed = summary(rows), summary(np.column_stack([t + 5 * CYCLE, q]))
    assert followed.failures == [] and followed.following.lapses == ()
    assert followed.delivered.largest_position_deviation_m < 1e-3
    (lapse,) = frozen.following.lapses
    assert 1.5 < lapse.start_s < 1.5 + LEAD and frozen.following.to_end(lapse)
    assert frozen.failures == [frozen.following.failure]
    assert frozen.setpoints == followed.setpoints
    assert (frozen.delivered.largest_position_deviation_m
            > 10 * frozen.setpoints.largest_position_deviation_m)


def test_a_real_time_playback_that_wanders_in_its_band_follows_and_a_stop_does_not():
    """The robot plays its setpoints with a lag that wanders between 20 and 180 ms (the
    band a real-time playback keeps to) and cuts a 3 mrad corner for 0.3 s: in real time's
    band and tolerance it followed; offline's lead and tolerance call it lapses. A robot
    stopped from 2 s is a lapse either way."""
    from pipeline.run.following import REALTIME_TOLERANCE

    t, q = _setpoints()
    s = np.arange(t[0] - 0.5, t[-1] + 0.5, CYCLE)
    lag = 0.1 + 0.08 * np.sin(2 * math.pi * 0.3 * s)
    positions = np.column_stack([np.interp(s - lag, t, q[:, a]) for a in range(7)])
    positions[(s > 3.0) & (s < 3.3), 2] += 0.003
    rows = np.column_stack([s + CLOCKS_APART, positions])
    wandering = follow(feedback_track(rows), t, q, SPEEDS, LEAD, REALTIME_TOLERANCE,
                       window=0.25)
    assert wandering.lapses == ()
    assert follow(feedback_track(rows), t, q, SPEEDS, LEAD).lapses != ()
    rows = _feedback(t, q, frozen_from=2.0)
    stopped = follow(feedback_track(rows), t, q, SPEEDS, LEAD, REALTIME_TOLERANCE, window=0.25)
    (lapse,) = stopped.lapses
    assert 2.0 < lapse.start_s < 2.5 and stopped.to_end(lapse)


def test_a_fast_robot_half_a_cycle_off_the_grid_follows_and_a_stopped_one_does_not():
    """Axes swinging at up to 0.9 rad/s (3.6 mrad a cycle) followed exactly, 2 ms off the
    setpoints' 4 ms grid, are up to half a step from the nearest setpoint time, more than the
    1 mrad tolerance: that is the grid, not the robot, and is no lapse; the same robot
    stopping is one."""
    t, slow = _setpoints(3.0)
    q = 6.0 * slow
    speed = np.abs(np.diff(q, axis=0)).max() / CYCLE
    assert speed > 0.8 and 0.5 * speed * CYCLE > FOLLOWING_TOLERANCE
    lag = LAG + 0.5 * CYCLE

    def rows(frozen_from=math.inf):
        s = np.arange(t[0] - 0.5, t[-1] + 0.5, CYCLE)
        positions = np.column_stack([np.interp(np.minimum(s - lag, frozen_from), t, q[:, a])
                                     for a in range(7)])
        return np.column_stack([s + CLOCKS_APART, positions])

    assert follow(feedback_track(rows()), t, q, SPEEDS, LEAD).lapses == ()
    stopped = follow(feedback_track(rows(frozen_from=1.5)), t, q, SPEEDS, LEAD)
    assert len(stopped.lapses) == 1 and stopped.lapses[0].start_s == pytest.approx(1.5, abs=0.05)
