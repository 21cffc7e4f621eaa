"""Benchmark: the robot motion stage per 60 Hz frame (IK, collision filter, Ruckig).

Two phases of ``--frames`` frames each, the IK warm-started frame to frame. Clear: a smooth
head trajectory around neutral (surge, heave and pitch sinusoids), which the clearance anchor
vouches for. Obstacle: the head driven 1.5 m down and back every 6 s (the cabin toward the
floor and the track), so the collision filter scales steps back and the braking paths are
checked near the obstacle. Prints the median and p99 cost of each layer per call, then per
path a frame took (the anchor's alone, or the collision filter's) the whole frame and its
collision layer (anchor, filter and checks together), against the 0.5 ms p99 target, as wall
time and as the thread's CPU time (which other processes on a shared machine disturb far
less).

    .venv/bin/python tools/bench_robot.py [--frames N]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from aircraft.attitude import rotation as zyx_rotation
from robot.cell import load_cell
from robot.model.kinematics import RobotModel
from robot.motion.stage import RobotMotionStage


def _clear(t: float) -> tuple[np.ndarray, np.ndarray]:
    position = np.array((0.3 * math.sin(0.5 * t), 0.0, 0.15 * math.sin(0.9 * t)))
    return position, zyx_rotation(0.0, math.radians(10) * math.sin(0.3 * t), 0.0)


def _obstacle(t: float) -> tuple[np.ndarray, np.ndarray]:
    depth = 1.5 * (0.5 - 0.5 * math.cos(2 * math.pi * t / 6.0))
    return np.array((0.0, 0.0, -depth)), np.eye(3)


def _row(name: str, cost: list[float]) -> str:
    if not cost:
        return f"{name:27} not called"
    us = np.array(cost) * 1e6
    return (f"{name:27} median {np.median(us):7.1f} us  p99 {np.percentile(us, 99):7.1f} us  "
            f"max {us.max():7.1f} us")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=6000, help="frames per phase")
    args = parser.parse_args()
    stage = RobotMotionStage(RobotModel(load_cell()))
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
    # The collision layer of a frame: every anchor cover, filter and check the stage makes,
    # the outermost call timed (they call one another); a frame that calls the filter took
    # the obstacle path.
    layer = {"time": 0.0, "depth": 0, "filtered": False}
    for owner, method in ((stage.anchor, "cover"), (stage.collision, "filter"),
                          (stage.collision, "safe"), (stage, "_path_keeps_margin")):
        original = getattr(owner, method)

        def in_layer(*a, _original=original, _method=method, **k):
            layer["filtered"] |= _method == "filter"
            layer["depth"] += 1
            start = clock()
            try:
                return _original(*a, **k)
            finally:
                layer["depth"] -= 1
                if layer["depth"] == 0:
                    layer["time"] += clock() - start

        setattr(owner, method, in_layer)
    paths: dict[str, dict[str, list[float]]] = {
        path: {"frame": [], "cpu": [], "collision": []} for path in ("anchor", "obstacle")}
    clear_frames: list[float] = []
    for phase in (_clear, _obstacle):
        stage.reset()
        for k in range(args.frames):
            t = k / 60
            position, rotation = phase(t)
            layer["time"], layer["filtered"] = 0.0, False
            start, start_cpu = clock(), time.thread_time()
            stage.step(t, position, rotation)
            wall, cpu = clock() - start, time.thread_time() - start_cpu
            path = paths["obstacle" if layer["filtered"] else "anchor"]
            path["frame"].append(wall)
            path["cpu"].append(cpu)
            path["collision"].append(layer["time"])
            if phase is _clear:
                clear_frames.append(wall)
    total = 2 * args.frames
    print(f"frames              {args.frames} clear, {args.frames} near the obstacle; events "
          f"{len(stage.events)}; a frame: collision queries {len(layers['collision']) / total:.3f}, "
          f"anchor measurements {len(layers['anchor']) / total:.3f}")
    print("per call")
    for name, cost in layers.items():
        print("  " + _row(name, cost))
    for name, path in paths.items():
        print(f"{name} path: {len(path['frame'])} frames")
        print("  " + _row("whole frame", path["frame"]))
        print("  " + _row("whole frame, CPU", path["cpu"]))
        print("  " + _row("collision layer", path["collision"]))
    # The host's own noise: the p99 of each stretch of 1000 clear frames (same work in each).
    clear = np.array(clear_frames) * 1e6
    blocks = [np.percentile(b, 99) for b in np.array_split(clear, max(1, len(clear) // 1000))]
    print(f"clear frame p99 per 1000 frames: best {min(blocks):.1f} us, median "
          f"{np.median(blocks):.1f} us, worst {max(blocks):.1f} us")
    print("target              whole frame p99 below 500 us")


if __name__ == "__main__":
    main()
