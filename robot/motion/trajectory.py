"""Trajectory limits: smooth setpoints for the seven axes at the controller cycle, Ruckig
where the limits bind.

Each 60 Hz frame brings a target configuration (from the IK and the collision filter); the
limiter produces the setpoints of the controller cycles that cover the frame (4 ms, or
4.032 ms on a real IRC5), jerk-limited and within the velocity and acceleration limits of the
cell.

The setpoints follow a uniform cubic B-spline whose control points are the frames' targets,
the newest of them the next target predicted (quadratic extrapolation of the last three,
clamped to the working limits): so the spline runs one frame (17 ms) behind the targets, not
two as a spline of the targets alone would, and stays inside the working limits. Each
frame's segment is the quadratic the last three targets continue into (its jerk zero); the
prediction's error e, the targets' third difference, appears at the frame's start as a small
step of the reference (e/6 in position, e/(2·frame) in velocity, e/frame² in acceleration),
which the tracking below smooths out. The setpoints track it with a small correction (clipped to the
jerk and acceleration limits) from within :data:`TRACKING_REACH` of it. A frame whose
setpoints would leave the velocity window, or exceed an acceleration or jerk limit, or that
starts farther from the spline than that (a step, an obstacle, a limit), is planned by
Ruckig instead, time-optimal toward the target; the setpoints take to the spline again once
they are within reach of it (while the target moves fast, Ruckig's frames lead the spline by
more than the reach, and Ruckig keeps the frames until the target slows).

Ruckig's community version ignores position limits, so the limiter enforces them itself:
targets are clamped to the working limits, and on every cycle each axis's allowed velocity
toward a limit is lowered to what it can still brake from, with the cell's acceleration and
jerk, before reaching it. An axis therefore never passes a limit and is always able to come
to rest before one.
"""

from __future__ import annotations

import numpy as np
from ruckig import InputParameter, Result, Ruckig, RuckigError, Synchronization, Trajectory

from aircraft.flight_model import FRAME_DT
from robot.cell import Cell
from robot.errors import RobotError
from robot.joint_command import CONTROLLER_CYCLE, JointCommand
from robot.motion.spline_tracking import FOLLOWED, follow_spline
from robot.speed_window import stopping_offset, velocity_window

TRACKING_POLE = 25.0
"""Where the setpoints' error from the spline decays [rad/s] (a triple pole: an error within
reach is gone within about a quarter of a second)."""

TRACKING_REACH = (5e-3, 5e-2)
"""The largest error from the spline [m or rad, m/s or rad/s per axis] the setpoints follow
it from, their jerk clipped to the limits where the spline's own passes them; a larger one
(a step, a braking frame) is Ruckig's to close: a linear law saturating far from its
reference overshoots."""

LIMIT_SHARE = 0.98
"""The share of each velocity, acceleration and jerk limit the limiter uses by default, so
that rounding never puts a setpoint over a limit."""


def braking_limits(cell: Cell, margin: float = LIMIT_SHARE) -> tuple[np.ndarray, np.ndarray]:
    """The acceleration and jerk (7,) the limiter of ``cell`` works and brakes with (its
    stop point, :meth:`TrajectoryLimiter.stop_point`): each axis's limit times ``margin``."""
    return (np.array([a.acceleration for a in cell.axes]) * margin,
            np.array([a.jerk for a in cell.axes]) * margin)


class TrajectoryLimiter:
    """Jerk-limited setpoints for the seven axes of ``cell``; cycle [s], frame [s]."""

    def __init__(self, cell: Cell, cycle: float = CONTROLLER_CYCLE, frame: float = FRAME_DT,
                 margin: float = LIMIT_SHARE, position_margin: float = 1e-4):
        """margin: fraction of each velocity, acceleration and jerk limit the limiter uses,
        so that rounding never puts a setpoint over a limit. position_margin [m or rad]: the
        limiter works inside the position limits by this much (the braking estimate starts
        from zero acceleration; an axis still accelerating toward a limit needs a little
        more room)."""
        self.cycle = cycle
        self.frame = frame
        self.lower = cell.lower + position_margin
        self.upper = cell.upper - position_margin
        self.v_max = np.array([a.speed for a in cell.axes]) * margin
        self.a_max, self.j_max = braking_limits(cell, margin)
        # The same as plain floats, for the per-axis arithmetic of every frame.
        self._lower, self._upper = self.lower.tolist(), self.upper.tolist()
        self._v_max, self._a_max, self._j_max = (self.v_max.tolist(), self.a_max.tolist(),
                                                 self.j_max.tolist())
        self._otg = Ruckig(7, cycle)
        self._inp = InputParameter(7)
        self._trajectory = Trajectory(7)
        self._inp.max_acceleration = self.a_max.tolist()
        self._inp.min_acceleration = (-self.a_max).tolist()
        self._inp.max_jerk = self.j_max.tolist()
        # Each axis follows its own target as fast as it can: tracking needs no common
        # arrival time, and per-axis profiles always exist.
        self._inp.synchronization = Synchronization.No
        _warm_up()
        self._time = 0.0  # of the last setpoint [s]
        self._origin = 0.0  # of the reset [s]
        self._frames = 0  # frames planned since the reset
        self._previous_target: np.ndarray | None = None
        self._history: tuple[np.ndarray, np.ndarray] | None = None
        """The last two targets, the newest first: with the frame's own, the spline's control
        points before the predicted one."""

    @property
    def state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Current (position, velocity, acceleration) of the seven axes."""
        inp = self._inp
        return (np.array(inp.current_position), np.array(inp.current_velocity),
                np.array(inp.current_acceleration))

    def reset(self, q: np.ndarray, t: float = 0.0) -> None:
        """Starts at rest at configuration q (clamped to the working limits) at time t [s]."""
        q = np.clip(np.asarray(q, dtype=float), self.lower, self.upper)
        self._inp.current_position = q.tolist()
        self._inp.current_velocity = [0.0] * 7
        self._inp.current_acceleration = [0.0] * 7
        self._inp.target_position = q.tolist()
        self._inp.target_velocity = [0.0] * 7
        self._inp.target_acceleration = [0.0] * 7
        self._time = self._origin = t
        self._frames = 0
        self._previous_target = q
        self._history = (q, q)

    def _velocity_window(self, position: list[float], velocity: list[float],
                         acceleration: list[float],
                         travel: list[float]) -> tuple[list[float], list[float]]:
        return velocity_window(position, velocity, acceleration, travel, self._lower,
                               self._upper, self._v_max, self._a_max, self._j_max)

    def snapshot(self) -> tuple:
        """The limiter's state, to :meth:`restore` if a planned frame is refused."""
        inp = self._inp
        return (list(inp.current_position), list(inp.current_velocity),
                list(inp.current_acceleration), self._time, self._frames,
                self._previous_target.copy(), self._history)

    def restore(self, snapshot: tuple) -> None:
        inp = self._inp
        (inp.current_position, inp.current_velocity, inp.current_acceleration, self._time,
         self._frames, self._previous_target, self._history) = snapshot

    def stop_point(self) -> np.ndarray:
        """Where each axis comes to rest if it brakes now (per axis, from its speed and its
        acceleration toward the direction of motion, or of the acceleration for an axis
        momentarily at rest; conservative)."""
        inp = self._inp
        stops = []
        for x, v, acc, lo, hi, a, j in zip(inp.current_position, inp.current_velocity,
                                           inp.current_acceleration, self._lower, self._upper,
                                           self._a_max, self._j_max, strict=True):
            stops.append(min(max(x + stopping_offset(v, acc, a, j), lo), hi))
        return np.array(stops)

    def hold(self) -> JointCommand:
        """Setpoints that bring every axis to rest at the current position (overshooting at
        most to :meth:`stop_point`) and come back to it."""
        position = np.array(self._inp.current_position)
        self._previous_target = position
        return self.step(position, smooth=False)

    def step(self, target: np.ndarray, smooth: bool = True) -> JointCommand:
        """Setpoints for the next frame toward ``target`` (seven axis positions). A non-finite
        target holds the previous one. ``smooth`` False: Ruckig, time-optimal, this frame
        (the spline is started again from the target)."""
        target = np.asarray(target, dtype=float)
        if not np.isfinite(target).all():
            target = self._previous_target
        target = np.minimum(np.maximum(target, self.lower), self.upper)
        # Feed-forward the target's own motion, stopping it where it meets a limit.
        velocity = (target - self._previous_target) / self.frame
        at_limit = (target <= self.lower) | (target >= self.upper)
        velocity[at_limit] = 0.0
        self._previous_target = target
        inp = self._inp
        # One velocity window for the whole frame, computed as if each axis were already as
        # far toward its limits as it can get within the frame (conservative).
        frame = self.frame
        travel = [abs(v) * frame + 0.5 * a * frame * frame
                  for v, a in zip(inp.current_velocity, self._a_max, strict=True)]
        up, down = self._velocity_window(inp.current_position, inp.current_velocity,
                                         inp.current_acceleration, travel)
        inp.max_velocity, inp.min_velocity = up, down
        start = self._time
        # The setpoints due by the end of this frame: 4 or 5 a 60 Hz frame on a 4 ms grid, so
        # that the grid keeps pace with the frames (250 setpoints a second, not 240).
        self._frames += 1
        frame_end = self._origin + self._frames * self.frame
        cycles = max(1, int((frame_end - self._time) / self.cycle + 1e-9))
        times = start + np.arange(1, cycles + 1) * self.cycle
        newest, previous = self._history
        predicted = np.minimum(np.maximum(3 * target - 3 * newest + previous, self.lower),
                               self.upper)
        points = (previous, newest, target, predicted)  # the oldest first
        self._history = (target, newest) if smooth else (target, target)
        planned = None
        if smooth:
            out = np.empty((3, cycles, 7))
            if follow_spline(np.array(points), (times - (frame_end - frame)) / frame, frame,
                             self.cycle, np.array(inp.current_position),
                             np.array(inp.current_velocity), np.array(inp.current_acceleration),
                             TRACKING_REACH[0], TRACKING_REACH[1], TRACKING_POLE, self.j_max,
                             self.a_max, self.lower, self.upper, np.array(up),
                             np.array(down), out) == FOLLOWED:
                planned = out[0], out[1], out[2]
        if planned is None:
            # Ruckig, time-optimal toward the target itself (a step, an obstacle, a limit);
            # the setpoints rejoin the spline once they are near enough to follow it.
            inp.target_position = target.tolist()
            limited = [min(max(v, lo * 0.9), hi * 0.9)
                       for v, lo, hi in zip(velocity.tolist(), down, up, strict=True)]
            planned = self._plan(cycles, target.tolist(), limited, [0.0] * 7)
        positions, velocities, accelerations = planned
        inp.current_position = positions[-1].tolist()
        inp.current_velocity = velocities[-1].tolist()
        inp.current_acceleration = accelerations[-1].tolist()
        self._time = start + cycles * self.cycle
        return JointCommand(start + self.cycle, self.cycle, positions, velocities, accelerations)

    def _plan(self, cycles: int, position, velocity, acceleration):
        """Ruckig, time-optimal toward the target state, sampled on this frame's cycles."""
        inp = self._inp
        inp.target_position, inp.target_velocity = position, velocity
        inp.target_acceleration = acceleration
        # One profile a frame, sampled on the controller grid: the same setpoints as updating
        # Ruckig every cycle toward an unchanged target, for a quarter of the work.
        try:
            result = self._otg.calculate(inp, self._trajectory)
        except (RuckigError, ValueError) as exc:
            raise RobotError(f"Ruckig failed at t={self._time:.3f} s: {exc}") from None
        if result not in (Result.Working, Result.Finished):
            raise RobotError(f"Ruckig failed ({result}) at t={self._time:.3f} s")
        return self._sample(cycles)

    def _sample(self, cycles: int):
        positions = np.empty((cycles, 7))
        velocities = np.empty((cycles, 7))
        accelerations = np.empty((cycles, 7))
        at_time = self._trajectory.at_time
        for k in range(cycles):
            positions[k], velocities[k], accelerations[k] = at_time((k + 1) * self.cycle)
        return positions, velocities, accelerations


def _warm_up() -> None:
    """Compiles (or loads from the cache) the smooth setpoints' kernel before the first frame
    needs it, so that no frame of a real-time loop pays for it."""
    z, one = np.zeros(7), np.ones(7)
    follow_spline(np.zeros((4, 7)), np.ones(1), FRAME_DT, CONTROLLER_CYCLE, z, z, z, 1.0, 1.0,
                  TRACKING_POLE, one, one, -one, one, one, -one, np.empty((3, 1, 7)))
