"""Workspace tools (thesis chapter 4): the collision-free configuration space of the wrist, the
reachable head envelope around a neutral pose, and the neutral pose that maximises it.

- :func:`wrist_space`: for every (q2, q3) on a grid, which (q4, q5) on a grid are collision
  free (other joints at neutral); :func:`largest_rectangle` then finds the largest block of
  q4/q5 ranges free for every (q2, q3) at once.
- :func:`head_envelope`: how far the head can translate along and rotate about each cell axis
  from a neutral pose, the other axes held at neutral, reached by the IK inside the working
  limits and keeping the collision margin (bisection along each direction).
- :func:`recommend_neutral`: among candidate neutral poses, the one whose envelope is largest
  (the smallest of its twelve one-sided reaches, normalised by the budget, is maximised).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from aircraft.attitude import rotation as zyx_rotation
from aircraft.motion_axes import MOTION_AXES
from robot.model.collision import CollisionFilter
from robot.model.kinematics import RobotModel
from robot.motion.ik import HeadIK

AXES = MOTION_AXES  # of the head envelope


@dataclass(frozen=True, slots=True)
class WristSpace:
    """q2, q3, q4, q5 grid values [rad]; free[i, j, k, l]: (q2_i, q3_j, q4_k, q5_l) is
    collision free."""

    q2: np.ndarray
    q3: np.ndarray
    q4: np.ndarray
    q5: np.ndarray
    free: np.ndarray


def wrist_space(model: RobotModel, collision: CollisionFilter, step_deg: float = 10.0) -> WristSpace:
    cell = model.cell
    step = math.radians(step_deg)

    def grid(axis: int) -> np.ndarray:
        lo, hi = cell.axes[axis].working
        return np.arange(math.ceil(lo / step) * step, hi + 1e-9, step)

    q2, q3, q4, q5 = grid(2), grid(3), grid(4), grid(5)
    free = np.zeros((len(q2), len(q3), len(q4), len(q5)), dtype=bool)
    q = cell.neutral.copy()
    for (i, a), (j, b), (k, c), (m, d) in itertools.product(enumerate(q2), enumerate(q3),
                                                            enumerate(q4), enumerate(q5)):
        q[2], q[3], q[4], q[5] = a, b, c, d
        free[i, j, k, m] = collision.safe(q)
    return WristSpace(q2, q3, q4, q5, free)


@dataclass(frozen=True, slots=True)
class WristRanges:
    """The q4/q5 cells free of collision for every q2/q3 within ``window`` [rad] of the
    neutral pose (``everywhere``, a q4 × q5 mask) and the largest block of them as q4 and q5
    ranges [rad] (None if no cell is free)."""

    everywhere: np.ndarray
    q4: tuple[float, float] | None
    q5: tuple[float, float] | None
    block: tuple[slice, slice] | None


def free_wrist_ranges(space: WristSpace, neutral: np.ndarray, window: float) -> WristRanges:
    """The wrist ranges of ``space`` that stay free for every q2/q3 within ``window`` [rad]
    of ``neutral`` (7 axes [m, rad])."""
    near2 = np.abs(space.q2 - neutral[2]) <= window + 1e-9
    near3 = np.abs(space.q3 - neutral[3]) <= window + 1e-9
    everywhere = space.free[np.ix_(near2, near3)].all(axis=(0, 1))
    block = largest_rectangle(everywhere)
    if block is None:
        return WristRanges(everywhere, None, None, None)
    q4, q5 = space.q4[block[0]], space.q5[block[1]]
    return WristRanges(everywhere, (float(q4[0]), float(q4[-1])), (float(q5[0]), float(q5[-1])),
                       block)


def largest_rectangle(mask: np.ndarray) -> tuple[slice, slice] | None:
    """The largest axis-aligned block of True cells in a 2-D mask (rows, columns), or None."""
    best, best_area = None, 0
    rows, cols = mask.shape
    heights = np.zeros(cols, dtype=int)
    for r in range(rows):
        heights = np.where(mask[r], heights + 1, 0)
        stack: list[int] = []
        for c in range(cols + 1):
            h = heights[c] if c < cols else 0
            while stack and heights[stack[-1]] >= h:
                top = stack.pop()
                height = heights[top]
                left = stack[-1] + 1 if stack else 0
                area = height * (c - left)
                if area > best_area:
                    best_area, best = area, (slice(r - height + 1, r + 1), slice(left, c))
            stack.append(c)
    return best


@dataclass(frozen=True, slots=True)
class Envelope:
    """One-sided reaches of the head from the neutral pose: minus[k], plus[k] for the axes
    x, y, z [m] and roll, pitch, yaw [rad] (both positive numbers)."""

    minus: np.ndarray
    plus: np.ndarray


def _reach(model, ik, collision, neutral, axis, sign, limit, steps) -> float:
    base = model.pose(neutral)

    def ok(amount: float) -> bool:
        target = base.copy()
        if axis < 3:
            target[axis, 3] += sign * amount
        else:
            angles = [0.0, 0.0, 0.0]
            angles[axis - 3] = sign * amount
            target[:3, :3] = zyx_rotation(*angles) @ base[:3, :3]
        result = ik.solve(target, neutral)
        return result.reached and collision.safe(result.q)

    lo, hi = 0.0, limit
    if ok(hi):
        return hi
    for _ in range(steps):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo


def head_envelope(model: RobotModel, neutral: np.ndarray, ik: HeadIK | None = None,
                  collision: CollisionFilter | None = None, max_translation: float = 2.0,
                  max_rotation: float = math.radians(60), steps: int = 10) -> Envelope:
    """Reaches along and about each axis, searched up to the given maxima [m, rad]."""
    ik = ik or HeadIK(model)
    collision = collision or CollisionFilter(model)
    minus, plus = np.zeros(6), np.zeros(6)
    for axis in range(6):
        limit = max_translation if axis < 3 else max_rotation
        minus[axis] = _reach(model, ik, collision, neutral, axis, -1.0, limit, steps)
        plus[axis] = _reach(model, ik, collision, neutral, axis, 1.0, limit, steps)
    return Envelope(minus, plus)


def envelope_score(envelope: Envelope, budget: np.ndarray) -> float:
    """The smallest one-sided reach divided by the budget of its axis (1: the budget fits)."""
    return float(min((envelope.minus / budget).min(), (envelope.plus / budget).min()))


def recommend_neutral(model: RobotModel, budget: np.ndarray, spread_deg: float = 10.0,
                      steps: int = 8) -> tuple[np.ndarray, Envelope, float]:
    """Searches neutral poses around the cell's (q2, q3, q5 moved by 0, ±spread) for the one
    with the largest :func:`envelope_score`; returns (neutral, its envelope, its score)."""
    ik, collision = HeadIK(model), CollisionFilter(model)
    cell = model.cell
    best = None
    offsets = (0.0, -math.radians(spread_deg), math.radians(spread_deg))
    for d2, d3, d5 in itertools.product(offsets, offsets, offsets):
        q = cell.neutral.copy()
        q[2] += d2
        q[3] += d3
        q[5] += d5
        if np.any(q < cell.lower) or np.any(q > cell.upper) or not collision.safe(q):
            continue
        envelope = head_envelope(model, q, ik, collision, steps=steps)
        score = envelope_score(envelope, budget)
        if best is None or score > best[2]:
            best = (q, envelope, score)
    return best
