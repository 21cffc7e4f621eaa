"""Benchmark: offline cost of flying a scenario with JSBSim (default: the LROP circuit).

Prints the wall time of whole flights (median and spread over repeats), the cost of one
60 Hz frame (two JSBSim steps, guidance and the input guard; median and p99) and the
flight's speed as a multiple of real time.

    .venv/bin/python tools/bench_flight.py [SCENARIO] [--repeats N]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from aircraft.flight import fly
from aircraft.jsbsim_model import JSBSimFlightModel
from aircraft.scenario import load_scenario


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="lrop-08r-circuit")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    scenario = load_scenario(args.scenario)
    walls, frame_costs, duration = [], [], 0.0
    for _ in range(args.repeats):
        stamps: list[float] = []

        def stamp(sample, phase, stamps=stamps):
            stamps.append(time.perf_counter())

        start = time.perf_counter()
        result = fly(scenario, JSBSimFlightModel, on_frame=stamp)
        walls.append(time.perf_counter() - start)
        frame_costs.extend(np.diff(stamps))
        duration = result.duration
    costs = np.array(frame_costs) * 1e6
    wall = statistics.median(walls)
    print(f"scenario            {scenario.name} ({scenario.aircraft}), {duration:.1f} s simulated, "
          f"{args.repeats} repeats")
    print(f"flight wall time    median {wall:.3f} s  (min {min(walls):.3f}, max {max(walls):.3f})")
    print(f"frame cost          median {np.median(costs):.1f} us  p99 {np.percentile(costs, 99):.1f} us"
          f"  (budget 16667 us: {16667 / np.percentile(costs, 99):.0f}x at p99)")
    print(f"speed               {duration / wall:.0f}x real time")


if __name__ == "__main__":
    main()
