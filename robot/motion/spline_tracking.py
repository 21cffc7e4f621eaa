"""The smooth setpoints of a frame, compiled (numba): the uniform cubic B-spline segment of
four targets sampled on the frame's controller cycles, followed from the current state with
a jerk correction, and checked against the limits (see :mod:`robot.motion.trajectory`).

Compiled on first use and cached on disk in the user's cache folder (``NUMBA_CACHE_DIR``,
else ``$XDG_CACHE_HOME/robocue/numba`` or ``~/.cache/robocue/numba``), never in the source tree.
"""

from __future__ import annotations

import os
from pathlib import Path

import numba
import numpy as np

if not numba.config.CACHE_DIR:  # before the cached functions are defined
    numba.config.CACHE_DIR = str(Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
                                 / "robocue" / "numba")

FOLLOWED, OUT_OF_REACH, BREAKS_A_LIMIT = 0, 1, 2
"""What :func:`follow_spline` returns: the setpoints are in ``out``; the state is too far
from the spline to follow it linearly; a setpoint would break a limit."""


@numba.njit(cache=True)
def follow_spline(points: np.ndarray, u: np.ndarray, frame: float, cycle: float,
                  p0: np.ndarray, v0: np.ndarray, a0: np.ndarray, reach_p: float,
                  reach_v: float, pole: float, j_max: np.ndarray, a_max: np.ndarray,
                  lower: np.ndarray, upper: np.ndarray, up: np.ndarray, down: np.ndarray,
                  out: np.ndarray) -> int:
    """Setpoints (``out``: 3 × cycles × axes of positions, velocities, accelerations) that
    follow the B-spline segment of ``points`` (4 × axes, the oldest first) at the parameters
    ``u`` (one per cycle, in (0, 1]; one segment a ``frame`` [s]) from the state (p0, v0,
    a0), each ``cycle`` [s]: each cycle's jerk is the segment's plus a correction of the
    error the cycle would leave at the segment's jerk (a triple pole at ``pole`` [rad/s]),
    clipped to ``j_max`` and to what keeps the acceleration within ``a_max``. The setpoints
    must keep the positions within [lower, upper], the velocities within [down, up], the
    accelerations within ±a_max and the jerks (from a0 on) within j_max."""
    k0, k1, k2 = pole**3, 3 * pole**2, 3 * pole
    axes = points.shape[1]
    dt = cycle
    for i in range(axes):
        q0, q1, q2, q3 = points[0, i], points[1, i], points[2, i], points[3, i]
        jerk = (-q0 + 3 * q1 - 3 * q2 + q3) / frame**3
        p, v, a = p0[i], v0[i], a0[i]
        for k in range(u.shape[0]):
            s = u[k]
            w = 1.0 - s
            ref_p = (w**3 * q0 + (3 * s**3 - 6 * s**2 + 4) * q1
                     + (-3 * s**3 + 3 * s**2 + 3 * s + 1) * q2 + s**3 * q3) / 6
            ref_v = (-(w**2) * q0 + (3 * s**2 - 4 * s) * q1 + (-3 * s**2 + 2 * s + 1) * q2
                     + s**2 * q3) / (2 * frame)
            ref_a = (w * q0 + (3 * s - 2) * q1 + (1 - 3 * s) * q2 + s * q3) / frame**2
            pe = p + v * dt + a * dt * dt / 2 + jerk * dt**3 / 6
            ve = v + a * dt + jerk * dt * dt / 2
            ae = a + jerk * dt
            error_p, error_v = ref_p - pe, ref_v - ve
            if abs(error_p) > reach_p or abs(error_v) > reach_v:
                return OUT_OF_REACH
            j = jerk + k0 * error_p + k1 * error_v + k2 * (ref_a - ae)
            j = min(max(j, -j_max[i]), j_max[i])
            j = min(max(j, (-a_max[i] - a) / dt), (a_max[i] - a) / dt)
            p_next = p + v * dt + a * dt * dt / 2 + j * dt**3 / 6
            v_next = v + a * dt + j * dt * dt / 2
            a_next = a + j * dt
            if (p_next < lower[i] or p_next > upper[i] or v_next > up[i] or v_next < down[i]
                    or abs(a_next) > a_max[i] or abs(a_next - a) / dt > j_max[i] * (1 + 1e-9)):
                return BREAKS_A_LIMIT
            p, v, a = p_next, v_next, a_next
            out[0, k, i], out[1, k, i], out[2, k, i] = p, v, a
    return FOLLOWED
