"""Benchmark: the robot stages per 60 Hz frame, warm-started IK and Ruckig limits.

Solves a smooth head trajectory around neutral (surge, heave and pitch sinusoids) frame by
frame, each IK warm-started from the previous solution, and passes each solution through the
trajectory limiter (four controller cycles a frame). Prints median and p99 per stage and for
both together against the 0.5 ms p99 target.

    .venv/bin/python tools/bench_robot.py [--frames N]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from robot.cell import load_cell
from robot.ik import HeadIK
from robot.model import RobotModel
from robot.trajectory import TrajectoryLimiter


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=6000)
    args = parser.parse_args()
    cell = load_cell()
    model = RobotModel(cell)
    ik = HeadIK(model)
    limiter = TrajectoryLimiter(cell)
    limiter.reset(cell.neutral)
    neutral = model.pose(cell.neutral)
    q = cell.neutral.copy()
    ik_cost, traj_cost, iterations = [], [], []
    clock = time.perf_counter
    for k in range(args.frames):
        t = k / 60
        target = neutral.copy()
        target[0, 3] += 0.3 * math.sin(0.5 * t)
        target[2, 3] += 0.15 * math.sin(0.9 * t)
        pitch = math.radians(10) * math.sin(0.3 * t)
        c, s = math.cos(pitch), math.sin(pitch)
        target[:3, :3] = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]) @ neutral[:3, :3]
        start = clock()
        result = ik.solve(target, q)
        middle = clock()
        limiter.step(result.q)
        end = clock()
        q = result.q
        ik_cost.append(middle - start)
        traj_cost.append(end - middle)
        iterations.append(result.iterations)
    ik_us, traj_us = np.array(ik_cost) * 1e6, np.array(traj_cost) * 1e6
    total = ik_us + traj_us
    print(f"frames              {args.frames}, IK iterations median {np.median(iterations):.0f}, "
          f"max {max(iterations)}")
    for name, cost in (("IK (warm start)", ik_us), ("Ruckig limits", traj_us), ("together", total)):
        print(f"{name:19} median {np.median(cost):7.1f} us  p99 {np.percentile(cost, 99):7.1f} us")
    print("target              p99 below 500 us per frame (collision filter not yet included)")


if __name__ == "__main__":
    main()
