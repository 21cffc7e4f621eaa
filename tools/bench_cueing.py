"""Benchmark: cost of motion cueing, streaming per frame and batch over a whole flight.

Flies the LROP circuit once with JSBSim (not timed), then for each algorithm prints the
streaming cost of one 60 Hz frame (median and p99 over every frame of the circuit, against
the 16.7 ms frame and the 20 us target) and the wall time of the batch form over the whole
circuit (median of repeats, against the 0.5 s target).

    .venv/bin/python tools/bench_cueing.py [SCENARIO] [--repeats N]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from aircraft.flight import fly
from aircraft.jsbsim_model import JSBSimFlightModel
from aircraft.scenario import load_scenario
from pipeline.cueing.config import load_config
from pipeline.cueing.washouts.filter_set import FilterSet
from pipeline.cueing.washouts.optimal import OptimalWashout
from pipeline.cueing.washouts.registry import ALGORITHMS, make_stage


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="lrop-08r-circuit")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    samples = fly(load_scenario(args.scenario), JSBSimFlightModel).samples
    config = load_config()
    print(f"input               {args.scenario}: {len(samples)} frames "
          f"({samples[-1].t:.1f} s simulated)")
    # The ga washout runs a filter file; the LQR design's own transfer functions stand in.
    filters = FilterSet.from_optimal(OptimalWashout(config.optimal))
    for algo in ALGORITHMS:
        stage = make_stage(algo, config, filters=filters)
        stage.reset(samples[0])
        costs = np.empty(len(samples))
        clock = time.perf_counter
        for k, sample in enumerate(samples):
            start = clock()
            stage.step(sample)
            costs[k] = clock() - start
        costs *= 1e6
        walls = []
        for _ in range(args.repeats):
            start = clock()
            make_stage(algo, config, filters=filters).run(samples)
            walls.append(clock() - start)
        batch = statistics.median(walls)
        print(f"{algo:10} streaming  median {np.median(costs):6.1f} us  p99 "
              f"{np.percentile(costs, 99):6.1f} us  (target 20 us; frame 16667 us)")
        print(f"{algo:10} batch      median {batch:.3f} s  (min {min(walls):.3f}; target 0.5 s; "
              f"{samples[-1].t / batch:.0f}x real time)")


if __name__ == "__main__":
    main()
