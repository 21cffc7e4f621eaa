"""The bridge's own limit check on every outgoing reference, independent of the stages before
it (safety layer 6 of docs/explanation/architecture.md).

A reference (seven SI axes, position and speed) passes only if it is finite, inside the
cell's working limits, within the speed limits, no further from the previous reference than
full speed allows in one cycle, no more of a speed change than full acceleration allows,
and slow enough near a limit to brake to rest before it. ``tolerance`` widens every limit
by a small factor for rounding and the playback-rate trim.
"""

from __future__ import annotations

import numpy as np

from robot.cell import Cell


def _first_problem(problems) -> str | None:
    """The first of (per-axis flags, message) that flags an axis, as one line naming it."""
    for bad, message in problems:
        if bad.any():
            axis = int(np.argmax(bad))
            return f"axis {axis} ({'track' if axis == 0 else f'joint {axis}'}): {message}"
    return None


class LimitGuard:
    def __init__(self, cell: Cell, cycle: float, tolerance: float = 1.02):
        self.cycle = cycle
        self.lower, self.upper = cell.lower, cell.upper
        self.v_max = np.array([a.speed for a in cell.axes]) * tolerance
        self.a_max = np.array([a.acceleration for a in cell.axes])
        self.j_max = np.array([a.jerk for a in cell.axes])
        self.step_max = self.v_max * cycle
        self.dv_max = self.a_max * tolerance * cycle
        self._a_twice, self._j_twice = np.tile(self.a_max, 2), np.tile(self.j_max, 2)
        self._last_travel: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def _braking_distance(self, speed: np.ndarray, d: np.ndarray, a: np.ndarray,
                          j: np.ndarray) -> np.ndarray:
        """Distance of a time-optimal jerk-limited stop from ``speed`` (≥ 0) while already
        decelerating at ``d`` (0 ≤ d ≤ a), at acceleration ``a`` and jerk ``j`` (any shape,
        element by element)."""
        # Fast: the deceleration grows from d to a, stays there, then eases off to zero.
        t1 = (a - d) / j
        v1 = speed - d * t1 - 0.5 * j * t1 * t1
        v2 = a * a / (2 * j)
        full = (speed * t1 - 0.5 * d * t1 * t1 - j * t1**3 / 6
                + (v1 * v1 - v2 * v2) / (2 * a) + a**3 / (6 * j * j))
        # Slow: it peaks at a_p < a (a_p² = (2jv + d²)/2), easing off as the speed reaches
        # zero; if even easing off at once brings the speed to zero first (a_p < d), the
        # axis stops on the way down.
        peak = np.sqrt((2 * j * speed + d * d) / 2)
        ta = np.maximum(peak - d, 0.0) / j
        va = speed - d * ta - 0.5 * j * ta * ta
        tb = peak / j
        eased = (speed * ta - 0.5 * d * ta * ta - j * ta**3 / 6
                 + va * tb - 0.5 * peak * tb * tb + j * tb**3 / 6)
        t0 = (d - np.sqrt(np.maximum(d * d - 2 * j * speed, 0.0))) / j
        easing = speed * t0 - 0.5 * d * t0 * t0 + j * t0**3 / 6
        return np.where(v1 >= v2, full, np.where(peak >= d, eased, easing))

    def stopping_distance(self, speed: np.ndarray, along: np.ndarray) -> np.ndarray:
        """Per axis, the furthest [m, rad] a time-optimal jerk-limited stop goes from
        ``speed`` (≥ 0) with ``along`` the acceleration in the direction of motion (> 0
        speeding up, < 0 already braking), at the cell's acceleration and jerk; ``speed``
        and ``along`` one row of the axes, or several rows (one call for them all)."""
        j = self.j_max
        a_max = np.broadcast_to(self.a_max, np.shape(speed))
        pushing = np.maximum(along, 0.0)
        # Speeding up: the acceleration is first brought to zero (p/j seconds), gaining
        # v·p/j + p³/3j² of distance and p²/2j of speed; the stop goes on from there.
        ramp = speed * pushing / j + pushing**3 / (3 * j * j)
        faster = speed + pushing**2 / (2 * j)
        braking = np.minimum(np.maximum(-along, 0.0), self.a_max)
        # Both cases in one evaluation (twice the axes): numpy's cost is per call, not per axis.
        n = np.shape(speed)[-1]
        if np.ndim(speed) == 1:
            a, jerk = self._a_twice, self._j_twice
        else:
            a = np.concatenate((a_max, a_max), axis=-1)
            jerk = np.broadcast_to(self._j_twice, a.shape)
        both = self._braking_distance(np.concatenate((faster, speed), axis=-1),
                                       np.concatenate((np.zeros_like(braking), braking), axis=-1),
                                       a, jerk)
        return np.where(along > 0, ramp + both[..., :n], both[..., n:])

    def stoppable(self, position: np.ndarray, velocity: np.ndarray,
                  previous_velocity: np.ndarray, spare: float = 0.0) -> np.ndarray:
        """Per axis, whether it can still come to rest before the limit it moves toward, with
        ``spare`` [m or rad] left over. The acceleration is the mean over the last cycle."""
        travel = self.braking_travel(velocity, previous_velocity)
        room = np.where(travel >= 0, self.upper - position, position - self.lower)
        return np.abs(travel) + spare <= room + 1e-6

    def braking_travel(self, velocity: np.ndarray, previous_velocity: np.ndarray) -> np.ndarray:
        """Per axis, the signed displacement [m, rad] of a time-optimal stop from
        ``velocity`` to rest, the acceleration being the mean over the last cycle: in the
        direction of motion, or, for an axis at rest that is accelerating, in the direction
        of its acceleration. The last answer is kept: the limit and the clearance guard ask
        it of the same reference."""
        last = self._last_travel
        if (last is not None and np.array_equal(last[0], velocity)
                and np.array_equal(last[1], previous_velocity)):
            return last[2]
        acceleration = (velocity - previous_velocity) / self.cycle
        direction = np.where(velocity != 0, np.sign(velocity), np.sign(acceleration))
        travel = direction * self.stopping_distance(np.abs(velocity), acceleration * direction)
        self._last_travel = (np.array(velocity, float), np.array(previous_velocity, float),
                             travel)
        return travel

    def braking_travels(self, velocities: np.ndarray,
                        previous_velocities: np.ndarray) -> np.ndarray:
        """:meth:`braking_travel` of several references at once (rows of the axes)."""
        acceleration = (velocities - previous_velocities) / self.cycle
        direction = np.where(velocities != 0, np.sign(velocities), np.sign(acceleration))
        return direction * self.stopping_distance(np.abs(velocities), acceleration * direction)

    def admits(self, positions: np.ndarray, velocities: np.ndarray) -> str | None:
        """None when every setpoint (n×7 positions [m, rad] and velocities) lies inside the
        working limits and below the speed limits, else why not (one line, naming the axis):
        a command asking for more is refused whole, before it reaches the player."""
        positions, velocities = np.atleast_2d(positions), np.atleast_2d(velocities)
        if not (np.isfinite(positions).all() and np.isfinite(velocities).all()):
            return "non-finite setpoint"
        return _first_problem((
            (((positions < self.lower) | (positions > self.upper)).any(axis=0),
             "setpoint outside the working limits"),
            ((np.abs(velocities) > self.v_max).any(axis=0), "setpoint speed above the limit")))

    def check(self, position: np.ndarray, velocity: np.ndarray, previous_position: np.ndarray,
              previous_velocity: np.ndarray) -> str | None:
        """None when the reference may be sent, else why not (one line, naming the axis)."""
        p, v = position, velocity
        if not (np.isfinite(p).all() and np.isfinite(v).all()):
            return "non-finite reference"
        problems = (
            ((p < self.lower) | (p > self.upper), "position outside the working limits"),
            (np.abs(v) > self.v_max, "speed above the limit"),
            (np.abs(p - previous_position) > self.step_max, "step larger than full speed allows"),
            (np.abs(v - previous_velocity) > self.dv_max, "speed change above the acceleration limit"),
            (~self.stoppable(p, v, previous_velocity), "too fast to stop before the limit"),
        )
        return _first_problem(problems)
