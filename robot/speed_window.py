"""How fast an axis may still move toward its limits: the speed it can brake from within a
distance, and each axis's velocity window at its position. Used by the trajectory limiter
and by the bridge's reference player."""

from __future__ import annotations

import math


def braking_speed(distance: float, acceleration: float, jerk: float) -> float:
    """Largest speed [units/s] from which an axis can still stop within ``distance`` with the
    given acceleration and jerk limits, starting from zero acceleration: the stopping
    distance v²/(2a) + v·a/j must not exceed the distance."""
    # v²/(2a) + v·a/j - d = 0  →  v = a·(-a/j + sqrt((a/j)² + 2d/a))
    ratio = acceleration / jerk
    d = max(distance, 0.0)
    return acceleration * (-ratio + math.sqrt(ratio * ratio + 2.0 * d / acceleration))


def stopping_offset(velocity: float, acceleration: float, a_max: float, j_max: float) -> float:
    """Signed distance [units] an axis moving at ``velocity`` with ``acceleration`` covers if
    it brakes now with the limits a_max and j_max (toward its direction of motion, or of its
    acceleration when momentarily at rest): an acceleration still pushing on is turned round
    at the jerk limit first (v·a/j + a³/3j², and a²/2j more speed), then the stop from zero
    acceleration (v²/2a + v·a/j). Conservative: the trajectory limiter's stop point."""
    moving = velocity if velocity != 0 else acceleration
    direction = 1.0 if moving > 0 else -1.0 if moving < 0 else 0.0
    pushing = max(acceleration * direction, 0.0)
    ramp = abs(velocity) * pushing / j_max + pushing**3 / (3 * j_max * j_max)
    speed = abs(velocity) + pushing**2 / (2 * j_max)
    return direction * (speed * speed / (2 * a_max) + speed * a_max / j_max + ramp)


def velocity_window(position, velocity, acceleration, travel, lower, upper, v_max, a_max,
                    j_max) -> tuple[list[float], list[float]]:
    """Per-axis (max, min) velocity: what each axis can still stop from before each limit,
    as if it were already ``travel`` closer to both. An axis still accelerating toward a
    limit keeps accelerating for a/j while its jerk turns the acceleration round; the
    distance and speed it gains meanwhile (v·a/j + a³/3j², a²/2j) are taken off what is
    allowed. Sequences of plain floats, one per axis: seven axes cost less so than as
    arrays."""
    # A small floor keeps Ruckig's profiles finite at a limit; from it an axis stops in
    # well under a micrometre (or microradian).
    floor = 1e-4
    up, down = [], []
    for x, v, acc, gone, lo, hi, v_top, a, j in zip(position, velocity, acceleration, travel,
                                                     lower, upper, v_max, a_max, j_max,
                                                     strict=True):
        toward_up, toward_down = max(acc, 0.0), max(-acc, 0.0)
        room_up = hi - x - gone - max(v, 0.0) * toward_up / j - toward_up**3 / (3 * j * j)
        room_down = x - gone - lo - max(-v, 0.0) * toward_down / j - toward_down**3 / (3 * j * j)
        up.append(max(floor, min(v_top, braking_speed(room_up, a, j) - toward_up**2 / (2 * j))))
        down.append(-max(floor, min(v_top, braking_speed(room_down, a, j)
                                    - toward_down**2 / (2 * j))))
    return up, down
