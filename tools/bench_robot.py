"""Benchmark: the robot motion stage per 60 Hz frame (IK, collision filter, Ruckig).

Drives the stage with a smooth head trajectory around neutral (surge, heave and pitch
sinusoids), the IK warm-started frame to frame, and prints the median and p99 cost of each
layer and of the whole frame (about four controller cycles of setpoints) against the 0.5 ms
p99 target, as wall time and as the thread's CPU time (which other processes on a shared
machine disturb far less).

    .venv/bin/python tools/bench_robot.py [--frames N]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from robot.cell import load_cell, rpy_matrix
from robot.model import RobotModel
from robot.motion_stage import RobotMotionStage


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=6000)
    args = parser.parse_args()
    stage = RobotMotionStage(RobotModel(load_cell()))
    stage.reset()
    clock = time.perf_counter
    # Each call, not each frame: collision queries and clearance-anchor measurements happen
    # on some frames only.
    layers = {"ik": [], "collision": [], "anchor": [], "ruckig": []}
    # Time the layers separately by wrapping them (the wrappers cost well under a microsecond).
    for name, owner, method in (("ik", stage.ik, "solve"), ("collision", stage.collision, "safe"),
                                ("anchor", stage.anchor, "measure"),
                                ("ruckig", stage.limiter, "step")):
        original = getattr(owner, method)

        def timed(*a, _original=original, _name=name, **k):
            start = clock()
            result = _original(*a, **k)
            layers[_name].append(clock() - start)
            return result

        setattr(owner, method, timed)
    frames, cpu = [], []
    for k in range(args.frames):
        t = k / 60
        position = np.array((0.3 * math.sin(0.5 * t), 0.0, 0.15 * math.sin(0.9 * t)))
        rotation = rpy_matrix(0.0, math.radians(10) * math.sin(0.3 * t), 0.0)
        start, start_cpu = clock(), time.thread_time()
        stage.step(t, position, rotation)
        frames.append(clock() - start)
        cpu.append(time.thread_time() - start_cpu)
    print(f"frames              {args.frames}, events {len(stage.events)}, a frame: collision "
          f"queries {len(layers['collision']) / args.frames:.3f}, anchor measurements "
          f"{len(layers['anchor']) / args.frames:.3f}")
    for name, cost in (*layers.items(), ("whole frame", frames), ("whole frame, CPU", cpu)):
        if not cost:
            print(f"{name:19} not called")
            continue
        us = np.array(cost) * 1e6
        print(f"{name:19} median {np.median(us):7.1f} us  p99 {np.percentile(us, 99):7.1f} us  "
              f"max {us.max():7.1f} us")
    # The host's own noise: the p99 of each stretch of 1000 frames (same work in each).
    blocks = [np.percentile(b, 99) for b in np.array_split(np.array(frames) * 1e6,
                                                            max(1, args.frames // 1000))]
    print(f"whole frame p99 per 1000 frames: best {min(blocks):.1f} us, median "
          f"{np.median(blocks):.1f} us, worst {max(blocks):.1f} us")
    print("target              whole frame p99 below 500 us")


if __name__ == "__main__":
    main()
