"""The MPC's plans as arrays of piecewise-constant accelerations, one row of the seven axes
per horizon step: one read from later on, one braking to rest, and one that goes on to its
end and brakes there (what a failed solve continues); and the frames each step covers, for
what is averaged over a step."""

from __future__ import annotations

import numpy as np

from aircraft.flight_model import FRAME_DT


def step_frames(steps) -> np.ndarray:
    """The frames each horizon step of ``steps`` [s] covers (at least one)."""
    return np.maximum(np.rint(np.asarray(steps) / FRAME_DT).astype(int), 1)


def shifted(plan: np.ndarray, steps: np.ndarray, delay: float) -> np.ndarray:
    """The ``plan`` over ``steps`` [s] from ``delay`` [s] after its start, on the same steps:
    each step's mean of it (zero beyond its end), so that the velocity it gives at every
    step's end is the plan's."""
    edges = np.concatenate(([0.0], np.cumsum(steps)))
    integral = np.vstack((np.zeros(plan.shape[1]), np.cumsum(steps[:, None] * plan, axis=0)))
    later = edges + delay
    k = np.clip(np.searchsorted(edges, later, side="right") - 1, 0, len(steps) - 1)
    share = np.clip((later - edges[k]) / steps[k], 0.0, 1.0)[:, None]
    moved = integral[k] + share * (integral[k + 1] - integral[k])
    return np.diff(moved, axis=0) / steps[:, None]


def braking_after(plan: np.ndarray, steps: np.ndarray, velocity: np.ndarray,
                  remaining: float, a_plan: np.ndarray) -> np.ndarray:
    """``plan`` from axes moving at ``velocity`` where it runs ``remaining`` [s] more, and
    from the first step that starts after that, braking each axis to rest within ``a_plan``
    (a remaining time ≤ 0 brakes from now)."""
    starts = np.concatenate(([0.0], np.cumsum(steps)[:-1]))
    plan, v = plan.copy(), np.array(velocity, float)
    for i, h in enumerate(steps):
        if starts[i] >= remaining - 1e-9:
            plan[i] = np.clip(-v / h, -a_plan, a_plan)
        v = v + h * plan[i]
    return plan
