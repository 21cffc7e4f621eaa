"""The bridge's reference generator: joint-command setpoints in, one reference per controller
cycle out, never waiting on the network.

Setpoints arrive over Zenoh a frame at a time, stamped on their own trajectory clock. The
player keeps them in a buffer and plays them back ``lead`` seconds behind the newest one,
interpolating (cubic Hermite on position and speed) at the controller's own cycle, which may
differ from the command grid (4.032 ms against 4 ms); a slow trim of the playback rate
(at most ±0.5 %) keeps the lead where it should be as the clocks drift.

States:

- waiting: no command yet; the reference holds the position the controller reported.
- resuming: a stream (new, or back after a stop) is joined by a jerk-limited Ruckig motion
  from where the reference is to the moving setpoint; following once it has caught up.
- following: the reference is the stream.
- stopping: commands stale (older than the watchdog), the buffer dry, a reference failing
  a guard, the bridge failing or going away: a jerk-limited stop to rest.
- holding: at rest, until fresh commands arrive.

Commands are taken in their publisher's numbering: one numbered below the newest taken is
late (or a duplicate) and dropped; a gap in the numbering (commands lost on the way) is
bridged by the interpolation when the setpoints on both sides are close enough in time.

Every reference passes :class:`robot.model.limit_guard.LimitGuard` (and, when the player has one,
:class:`robot.model.clearance_guard.ClearanceGuard`) before it is returned; one that would not is
replaced by the start of a stop from the last good one. A stop itself is the last resort:
it is sent clipped to the working limits even if the limit guard finds fault with it
(``braking_faults``; the checks on the references before it keep this from happening).
"""

from __future__ import annotations

import collections
import math

import numpy as np
from ruckig import ControlInterface, InputParameter, OutputParameter, Result, Ruckig, Synchronization

from robot.cell import Cell
from robot.link.command_numbers import PublisherNumbers
from robot.link.config import BridgeSettings
from robot.link.messages import ReceivedCommand
from robot.link.playback import Reference, brake, sample
from robot.model.clearance_guard import ClearanceGuard
from robot.model.kinematics import RobotModel
from robot.model.limit_guard import LimitGuard
from robot.speed_window import velocity_window

WAITING, RESUMING, FOLLOWING, STOPPING, HOLDING = (
    "waiting", "resuming", "following", "stopping", "holding")

RATE_TRIM = 0.005
"""Largest playback-rate correction (fraction)."""
RATE_GAIN = 0.2
"""Playback-rate correction per second of lead error [1/s]."""
LOOK_AHEAD = 0.1
"""A resuming reference's speed window is drawn as if each axis were already this far [s]
ahead toward its limits: the window shrinks as an axis nears a limit, and Ruckig, not
seeing it coming, needs the warning."""
RESUME_SPEED = 0.5
"""Fraction of each axis's speed a resuming reference may use to join the stream."""
BRAKE_SPARE = 0.002
"""A joining axis brakes while it still has this much room [m, rad] beyond its stopping
distance: the limit guard estimates acceleration from the last cycle's mean, a little off
the true one."""
LEAD_SMOOTHING = 0.5
"""Time constant [s] of the average lead the rate trim follows."""
CAUGHT_UP = (5e-5, 1e-3)
"""A resuming reference has caught up with the stream within this position [m, rad] and
speed [m/s, rad/s] on every axis."""


class ReferencePlayer:
    """Plays joint commands for ``cell`` at the controller ``cycle`` [s]; with ``model`` (the
    cell's robot model) every reference also passes the clearance guard."""

    def __init__(self, cell: Cell, settings: BridgeSettings, cycle: float, lockstep: bool = False,
                 model: RobotModel | None = None):
        self.settings = settings
        self.lockstep = lockstep
        """Simulated time: no watchdog on the wall clock, no playback-rate trim, no lead."""
        self.cycle = cycle
        self._axes = len(cell.axes)
        self.guard = LimitGuard(cell, cycle, settings.speed_tolerance)
        self.clearance = None if model is None else ClearanceGuard(model, self.guard)
        self.state = WAITING
        self._stream: collections.deque[tuple[float, np.ndarray, np.ndarray]] = collections.deque()
        self._source: str | None = None
        self._numbers = PublisherNumbers()
        self._last_arrival = -math.inf
        self._tau = 0.0
        self.rate = 1.0
        self._smoothed_lead = settings.lead
        self._position: np.ndarray | None = None
        self._velocity = np.zeros(self._axes)
        self._acceleration = np.zeros(self._axes)
        self.events: collections.deque[str] = collections.deque(maxlen=20)
        self.counts = collections.Counter()
        self._otg = Ruckig(self._axes, cycle)
        self._inp = InputParameter(self._axes)
        self._out = OutputParameter(self._axes)
        self._profiles: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        """The Ruckig steps (position, velocity, acceleration) planned in the last cycle."""
        self._start_acceleration = np.zeros(self._axes)
        self._v_max = np.array([a.speed for a in cell.axes])
        self._inp.max_velocity = self._v_max.tolist()
        self._inp.max_acceleration = [a.acceleration for a in cell.axes]
        self._inp.max_jerk = [a.jerk for a in cell.axes]
        self._inp.synchronization = Synchronization.No

    # -- input (from the Zenoh thread; the bridge holds a lock around both calls) ---------

    def add(self, received: ReceivedCommand, now: float) -> bool:
        """Takes the setpoints of a joint command that arrived at ``now`` [s, monotonic];
        False when it was dropped as late or duplicated (counted in ``commands_late``)."""
        command = received.command
        newest = self._stream[-1][0] if self._stream else None
        numbers, lost = self._numbers, 0
        if numbers.is_late(received.source, received.seq):
            self.counts["commands_late"] += 1
            return False
        last = numbers.last(received.source)
        if received.seq and last and received.source == self._source and newest is not None:
            lost = max(received.seq - last - 1, 0)
        numbers.take(received.source, received.seq)
        # A gap its numbering explains (commands lost on the way) is bridged up to the
        # watchdog's age; a larger one, or a jump in the publisher's clock, is a new stream.
        span = len(command) * command.cycle
        gap = 2.5 * max(command.cycle, self.cycle)
        if lost:
            gap = max(gap, min(gap + lost * span, self.settings.watchdog))
        if (received.source != self._source or newest is None
                or command.t < newest - 1e-9 - span
                or command.t > newest + gap):
            # Another publisher, a restart, or a jump in its clock: a new stream, joined
            # smoothly from wherever the reference is.
            if self._source is not None and received.source != self._source:
                self._event(f"new command stream from {received.source or '?'}")
            self._stream.clear()
            self._source = received.source
            newest = None
            if self.state in (FOLLOWING, RESUMING):
                self.state = RESUMING
                self._tau = math.nan  # set when the new stream has its lead
        elif lost:
            self._event(f"{lost} joint command(s) lost before #{received.seq}: bridged")
        self.counts["commands_lost"] += lost
        for k in range(len(command)):
            t = command.t + k * command.cycle
            if newest is None or t > newest + 1e-9:
                self._stream.append((t, command.positions[k].copy(), command.velocities[k].copy()))
                newest = t
        self._last_arrival = now
        self.counts["commands"] += 1
        return True

    def refused(self, source: str, seq: int) -> None:
        """Command ``seq`` of publisher ``source`` was refused by the bridge: its number is
        taken, so the next one is not counted as following a loss."""
        self._numbers.refused(source, seq)

    # -- output (the EGM thread, once per controller cycle) ---------------------------------

    def next(self, now: float, feedback: np.ndarray | None) -> Reference:
        """The reference for the controller cycle that started at ``now`` [s, monotonic];
        ``feedback`` (seven SI axes) is where the controller says the robot is, used before
        the first command."""
        if self._position is None:
            if feedback is None:
                raise ValueError("the first reference needs the controller's feedback")
            self._position = np.array(feedback, dtype=float)
        fresh = self.lockstep or now - self._last_arrival <= self.settings.watchdog
        if self.state in (FOLLOWING, RESUMING) and not fresh:
            self._start_stop("watchdog: commands are "
                             f"{(now - self._last_arrival) * 1000:.0f} ms old", "watchdog_stops")
        # A stop runs to rest before a stream is joined again.
        if self.state in (WAITING, HOLDING) and fresh and self._ready():
            self._start_resume()
        if self.state == RESUMING and math.isnan(self._tau) and self._ready():
            self._tau = self._joining_time()
        self._start_acceleration = self._profile_acceleration()
        self._profiles = []
        position, velocity = self._advance()
        # A stop (already under way, or started in this cycle) is the best the player can do:
        # it stands, clipped to the working limits, and is counted if the limit guard finds
        # fault with it. Planning it again would advance Ruckig's profile a second cycle (its
        # input unchanged).
        braking = self.state in (STOPPING, HOLDING)
        problem = self.guard.check(position, velocity, self._position, self._velocity)
        if problem is not None and braking:
            self.counts["braking_faults"] += 1
            if self.counts["braking_faults"] == 1:
                self._event(f"limit guard on a stop (sent clipped): {problem}")
        elif problem is not None:
            self._start_stop(f"limit guard: {problem}", "limit_stops")
        elif self.clearance is not None and not braking:
            problem = self.clearance.check(position, velocity, self._position, self._velocity)
            if problem is not None:
                self._start_stop(f"clearance guard: {problem}", "clearance_stops")
        if problem is not None:
            if not braking:
                position, velocity = self._advance()
            position = np.minimum(np.maximum(position, self.guard.lower), self.guard.upper)
        return self._take(position, velocity)

    def _profile_acceleration(self) -> np.ndarray:
        """The acceleration this cycle starts from: on an axis whose last reference was a
        Ruckig step, that step's own acceleration; the mean over the last cycle lags it by
        half a cycle of jerk, which, fed back every cycle, halves the jerk of a stop's
        easing-off and makes it overshoot rest."""
        acceleration = self._acceleration
        for position, velocity, planned in self._profiles:
            taken = (position == self._position) & (velocity == self._velocity)
            acceleration = np.where(taken, planned, acceleration)
        return acceleration

    def _take(self, position: np.ndarray, velocity: np.ndarray) -> Reference:
        self._acceleration = (velocity - self._velocity) / self.cycle
        self._position, self._velocity = position, velocity
        return Reference(position, velocity, self.state)

    def fail(self, why: str) -> None:
        """Something around the player failed (an exception on a thread of the bridge): a
        stop from the last reference; fresh commands are joined again afterwards."""
        self._start_stop(why, "failure_stops")  # the bridge counts them as internal errors
        self._stream.clear()

    def halt(self, why: str) -> None:
        """A stop from the last reference (none waiting), no stream after it (the bridge going away)."""
        if self.state != WAITING:
            self._start_stop(why, "halts")
        self._stream.clear()

    def brake_from(self, position: np.ndarray, velocity: np.ndarray) -> Reference:
        """A reference made without the planner, braking at full deceleration from the one
        the controller was last sent (position [m, rad], velocity), which becomes the
        player's last reference: for a cycle whose work failed."""
        self._position, self._velocity = np.array(position, float), np.array(velocity, float)
        self._profiles = []
        position, velocity = brake(self._position, self._velocity, self.guard.a_max, self.cycle)
        position = np.minimum(np.maximum(position, self.guard.lower), self.guard.upper)
        return self._take(position, velocity)

    def restart(self) -> None:
        """The controller restarted: the next reference starts from its feedback, at rest,
        and a fresh stream is joined from there."""
        self._position = None
        self._velocity = np.zeros(self._axes)
        self._acceleration = np.zeros(self._axes)
        self._profiles = []
        self.state = WAITING
        self._event("controller restarted: starting from its feedback")

    @property
    def lead(self) -> float:
        """How far [s] the newest setpoint is ahead of playback (0 without a stream)."""
        if not self._stream or self.state not in (FOLLOWING, RESUMING) or math.isnan(self._tau):
            return 0.0
        return self._stream[-1][0] - self._tau

    @property
    def last_arrival(self) -> float:
        """When [s, monotonic] the last joint command arrived (-inf before the first)."""
        return self._last_arrival

    def _event(self, message: str) -> None:
        self.events.append(message)

    def _ready(self) -> bool:
        lead = 0.0 if self.lockstep else self.settings.lead
        return bool(self._stream) and self._stream[-1][0] - self._stream[0][0] >= lead

    def covers_next(self) -> bool:
        """Whether the next cycle can be answered from what is here (lockstep: answer now):
        following, when the commands reach it; stopping or at rest, always (the player
        makes the motion itself); waiting, once a first command is here."""
        if self.state in (FOLLOWING, RESUMING) and not math.isnan(self._tau):
            return bool(self._stream) and self._stream[-1][0] >= self._tau + self.cycle - 1e-9
        if self.state in (STOPPING, HOLDING):
            return True
        return bool(self._stream)

    def _joining_time(self) -> float:
        """The trajectory time [s] a stream is joined at, a cycle before the first one
        played: lockstep plays every setpoint from the first; real time joins ``lead``
        behind the newest."""
        if self.lockstep:
            return self._stream[0][0] - self.cycle
        return self._stream[-1][0] - self.settings.lead

    def _start_resume(self) -> None:
        self.state = RESUMING
        self._tau = self._joining_time()
        self.rate = 1.0
        self._smoothed_lead = self.settings.lead
        self._event("resuming: joining the command stream")

    def _start_stop(self, why: str, counter: str) -> None:
        if self.state in (STOPPING, HOLDING):
            return
        self.state = STOPPING
        self.counts[counter] += 1
        self._event(f"stopping: {why}")
        if counter == "underruns" or counter == "watchdog_stops":
            self._stream.clear()

    def _sample(self, tau: float) -> tuple[np.ndarray, np.ndarray] | None:
        return sample(self._stream, tau)

    def _ruckig(self, target: tuple[np.ndarray, np.ndarray] | None) -> tuple[np.ndarray, np.ndarray]:
        """One cycle of a jerk-limited motion from the current reference: toward ``target``
        (position, velocity), or to rest when None."""
        inp, out = self._inp, self._out
        inp.current_position = self._position.tolist()
        inp.current_velocity = self._velocity.tolist()
        inp.current_acceleration = self._start_acceleration.tolist()
        if target is None:
            # A stop uses the axes' whole speed range: a join's narrowed window may no longer
            # hold the current speed, and Ruckig would chase the window instead of rest.
            inp.control_interface = ControlInterface.Velocity
            inp.max_velocity, inp.min_velocity = self._v_max.tolist(), (-self._v_max).tolist()
            inp.target_velocity = [0.0] * self._axes
            inp.target_acceleration = [0.0] * self._axes
        else:
            # Joining a stream: at most RESUME_SPEED of each axis's speed, and never faster
            # toward a limit than the axis can still brake from (Ruckig itself knows no
            # position limits).
            guard = self.guard
            ahead = LOOK_AHEAD
            travel = (np.abs(self._velocity) * ahead + 0.5 * guard.a_max * ahead**2).tolist()
            up, down = velocity_window(
                self._position.tolist(), self._velocity.tolist(), self._start_acceleration.tolist(),
                travel, guard.lower.tolist(), guard.upper.tolist(),
                (self._v_max * RESUME_SPEED).tolist(), (guard.a_max * 0.8).tolist(),
                (guard.j_max * 0.8).tolist())
            # Ruckig overshoots a shrinking speed limit a little (its jerk is limited too):
            # the window is drawn with a fifth of the acceleration and jerk to spare.
            up, down = np.array(up), np.array(down)
            inp.control_interface = ControlInterface.Position
            inp.max_velocity, inp.min_velocity = up.tolist(), down.tolist()
            inp.target_position = target[0].tolist()
            inp.target_velocity = np.clip(target[1], down * 0.95, up * 0.95).tolist()
            inp.target_acceleration = [0.0] * self._axes
        try:
            result = self._otg.update(inp, out)
        except Exception:  # ruckig.RuckigError derives from Exception alone
            result = Result.Error
        if result not in (Result.Working, Result.Finished):
            # No profile (should not happen inside the limits): brake at full deceleration.
            self.counts["ruckig_errors"] += 1
            return brake(self._position, self._velocity, self.guard.a_max, self.cycle)
        step = (np.array(out.new_position), np.array(out.new_velocity),
                np.array(out.new_acceleration))
        self._profiles.append(step)
        return step[0].copy(), step[1].copy()

    def _advance(self) -> tuple[np.ndarray, np.ndarray]:
        """Position and velocity of this cycle in the current state."""
        if self.state in (FOLLOWING, RESUMING) and not math.isnan(self._tau):
            self._tau += self.cycle * self.rate
            target = self._sample(self._tau)
            if target is None:
                self._start_stop("the setpoint buffer ran dry", "underruns")
            else:
                lead = self._stream[-1][0] - self._tau
                if self.lockstep:
                    lead = self.settings.lead  # simulated time: played at the commands' pace
                if lead > self.settings.max_lead:
                    self._event(f"the stream is {lead * 1000:.0f} ms ahead: joining it again")
                    self.counts["resyncs"] += 1
                    self._start_resume()
                    return self._advance()
                # The lead jumps by a frame with every command; the trim follows its average.
                self._smoothed_lead += (lead - self._smoothed_lead) * min(1.0, self.cycle / LEAD_SMOOTHING)
                error = self._smoothed_lead - self.settings.lead
                self.rate = 1.0 + max(-RATE_TRIM, min(RATE_TRIM, RATE_GAIN * error))
                if self.state == FOLLOWING:
                    return target[0], target[1] * self.rate
                position, velocity = self._ruckig((target[0], target[1] * self.rate))
                late = ~self.guard.stoppable(position, velocity, self._velocity, BRAKE_SPARE)
                if late.any():
                    # An axis that would no longer stop before its limit brakes instead.
                    braked = self._ruckig(None)
                    position = np.where(late, braked[0], position)
                    velocity = np.where(late, braked[1], velocity)
                if (np.abs(position - target[0]).max() < CAUGHT_UP[0]
                        and np.abs(velocity - target[1] * self.rate).max() < CAUGHT_UP[1]):
                    self.state = FOLLOWING
                    self._event("following the command stream")
                return position, velocity
        if self.state == RESUMING:  # waiting for the new stream's lead: keep decelerating
            return self._ruckig(None)
        if self.state == STOPPING:
            position, velocity = self._ruckig(None)
            if np.abs(velocity).max() < 1e-6 and np.abs(self._acceleration).max() < 1e-3:
                self.state = HOLDING
                self._event("at rest: holding")
                return position, np.zeros(self._axes)
            return position, velocity
        return self._position.copy(), np.zeros(self._axes)
