"""Benchmark: real-time pacing of a JSBSim flight at 60 Hz.

Flies a scenario with ``realtime`` for a given time (default: the LROP circuit for 60 s)
and prints the mean frame period against 16.667 ms, the spread of frame start times
(median and p99 of the deviation from the period), late frames, and the gap between
simulated and wall time at the end.

    .venv/bin/python tools/bench_realtime.py [SCENARIO] [--seconds S]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from aircraft.flight import fly
from aircraft.flight_model import FRAME_DT
from aircraft.jsbsim_model import JSBSimFlightModel
from aircraft.scenario import load_scenario


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="lrop-08r-circuit")
    parser.add_argument("--seconds", type=float, default=60.0)
    args = parser.parse_args()
    scenario = load_scenario(args.scenario)
    stamps: list[tuple[float, float]] = []
    result = fly(scenario, JSBSimFlightModel, realtime=True, until=args.seconds,
                 on_frame=lambda s, p: stamps.append((s.t, time.monotonic())))
    sim = np.array([t for t, _ in stamps])
    wall = np.array([w for _, w in stamps]) - stamps[0][1]
    periods = np.diff(wall) * 1e3
    jitter = np.abs(periods - FRAME_DT * 1e3)
    mean = wall[-1] / (len(wall) - 1) * 1e3
    print(f"scenario            {scenario.name}, {sim[-1]:.2f} s simulated, {len(sim)} frames")
    print(f"mean frame period   {mean:.4f} ms (target {FRAME_DT * 1e3:.4f} ms, "
          f"off by {abs(mean - FRAME_DT * 1e3) * 1e3:.1f} us)")
    print(f"period deviation    median {np.median(jitter) * 1e3:.0f} us"
          f"  p99 {np.percentile(jitter, 99) * 1e3:.0f} us  max {jitter.max() * 1e3:.0f} us")
    print(f"late frames         {result.pacing.late} (> 2 ms late;"
          f" worst {result.pacing.worst_late * 1e3:.2f} ms)")
    print(f"sim - wall at end   {(sim[-1] - wall[-1]) * 1e3:+.2f} ms"
          f" (one frame = {FRAME_DT * 1e3:.2f} ms)")


if __name__ == "__main__":
    main()
