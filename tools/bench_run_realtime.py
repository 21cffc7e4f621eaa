"""Benchmark: the frame cost inside ``robocue run --realtime`` (the flight paced at 60 Hz,
the bridge and the mock controller as processes on their own 4 ms clock).

Runs the run --repeats times (takeoff-rotation by default) and prints per stage (flight,
cueing, robot, publish) and end to end (the chain: flight frame to command published) the
median and p99 [us], the whole frame's (with the recording and the link's check) and the
controller's cycles without a reply.

    .venv/bin/python tools/bench_run_realtime.py [SCENARIO] [--repeats N] [--algo A]
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from pipeline.chain.motion_chain import STAGES
from pipeline.cueing.config import load_config
from pipeline.run.scenario_run import run
from robot.cell import load_cell


def _us(values) -> str:
    values = np.asarray(values) * 1e6
    return f"{np.median(values):7.0f} / {np.percentile(values, 99):7.0f}"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="takeoff-rotation")
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--algo", default="optimal")
    args = parser.parse_args()
    config, cell = load_config(), load_cell()
    p99s = []
    for k in range(args.repeats):
        with tempfile.TemporaryDirectory(prefix="robocue-bench-") as directory:
            outcome = run(args.scenario, config, cell, Path(directory) / "run.db",
                          algo=args.algo, realtime=True)
        costs = np.array([f.costs for f in outcome.frames[1:]])
        total = costs.sum(axis=1)
        print(f"run {k + 1}: {len(outcome.frames)} frames   median / p99 [us]")
        for i, stage in enumerate(STAGES):
            print(f"  {stage:<12} {_us(costs[:, i])}")
        print(f"  {'end to end':<12} {_us(total)}")
        print(f"  {'whole frame':<12} {_us(outcome.frame_costs)}")
        controller = outcome.summary.controller
        print(f"  controller: {controller.cycles} cycles, {controller.missed_replies} without a "
              f"reply, {controller.faults} faults")
        p99s.append(np.percentile(total, 99) * 1e6)
    print(f"{args.scenario}: end-to-end p99 {np.median(p99s):.0f} us (median of {len(p99s)})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
