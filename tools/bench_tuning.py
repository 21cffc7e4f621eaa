"""Benchmark: the genetic-algorithm tuning, population 60 × 100 generations on a 50 s input.

Flies cruise-1c with JSBSim (50 s, not timed), then:

- runs the whole tuning in one process and split over two, and prints the wall times of
  the genetic algorithm (target 10 s or less on this 2-core machine) and of the whole
  ``tune()`` (besides the GA: the objectives and their start, and the check of the best
  candidates with the cueing stage itself);
- times one generation evaluated the way a python-control user would (every candidate's
  W_ij, and the vestibular models, through ``control.forced_response``) against the
  project's vectorised evaluation of the same generation, and prints the ratio (target at
  least 50×), with both objectives side by side (they differ only by the discretisation:
  python-control holds the input between samples, the project uses the bilinear transform).

    .venv/bin/python tools/bench_tuning.py [SCENARIO] [--generations N]
"""

from __future__ import annotations

import argparse
import statistics
import time
from dataclasses import replace

import control
import numpy as np

from aircraft.flight import fly
from aircraft.jsbsim_model import JSBSimFlightModel
from aircraft.scenario import load_scenario
from pipeline.cueing.config import load_config
from pipeline.cueing.washouts.base import CHANNELS
from pipeline.cueing.washouts.filter_set import INPUTS, FilterSet
from pipeline.cueing.washouts.ga import INPUT_INDEX
from pipeline.cueing.washouts.optimal import OptimalWashout
from pipeline.tuning.config import load_tuning
from pipeline.tuning.objective import PopulationObjective
from pipeline.tuning.tune import settling_time, tune, tuning_input


def evaluate_with_control(objective: PopulationObjective, population: np.ndarray) -> np.ndarray:
    """The same objective, each candidate simulated with control.forced_response."""
    nums, dens = objective.coefficients(population)
    t = objective.t
    count = population.shape[0]
    outputs = {}
    feasible = np.ones(count, dtype=bool)
    for cell, (channel, i, j, _) in enumerate(objective.base.cells()):
        x = objective.u[:, INPUT_INDEX[INPUTS[channel][j]]]
        rows = []
        for p in range(count):
            system = control.tf(nums[cell][p], dens[cell][p])
            feasible[p] &= bool(np.all(np.real(control.poles(system)) < 0))
            rows.append(control.forced_response(system, T=t, U=x).outputs)
        outputs[(channel, i, j)] = np.array(rows)
    sensors = {axis: control.tf(*objective.vestibular.channel(axis).transfer_function())
               for axis in range(6)}

    def sense(axis, signal):
        return np.array([control.forced_response(sensors[axis], T=t, U=row).outputs
                         for row in signal])

    return objective.score(outputs, feasible, sense)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="cruise-1c")
    parser.add_argument("--generations", type=int, default=100)
    args = parser.parse_args()
    samples = fly(load_scenario(args.scenario), JSBSimFlightModel).samples
    config, tuning = load_config(), load_tuning()
    base = FilterSet.from_optimal(OptimalWashout(config.optimal))
    item = tuning_input(args.scenario, samples, config, settling_time(base))
    objective = PopulationObjective(base, item.u, item.dt, tuning.weights, config.budget,
                                    config.vestibular, config.tilt_rate_limit)
    print(f"input               {args.scenario}: {len(item.u)} frames ({item.duration:.1f} s), "
          f"{base.genes} genes, {len(CHANNELS)} channels")
    ga = replace(tuning.ga, generations=args.generations)
    tuning = replace(tuning, ga=ga)
    for workers in (1, 2):
        began = time.perf_counter()
        outcome = tune([item], base, config, tuning, workers=workers)
        whole = time.perf_counter() - began
        result = outcome.result
        print(f"tuning, {workers} process{'es' if workers > 1 else '  '} {ga.population} x "
              f"{result.generations} generations: GA {outcome.seconds:.2f} s (target 10 s), "
              f"whole tune() {whole:.2f} s; "
              f"objective {outcome.start_objective:.5f} -> {result.objective:.5f}")
    rng = np.random.default_rng(7)
    population = np.clip(np.exp(rng.normal(0.0, 0.05, (ga.population, base.genes))),
                         ga.bound, 1 / ga.bound)
    population[0] = 1.0
    ours = []
    for _ in range(5):
        began = time.perf_counter()
        mine = objective.evaluate(population)
        ours.append(time.perf_counter() - began)
    began = time.perf_counter()
    theirs = evaluate_with_control(objective, population)
    control_time = time.perf_counter() - began
    ours_median = statistics.median(ours)
    finite = np.isfinite(mine) & np.isfinite(theirs)
    gaps = np.abs(mine[finite] - theirs[finite]) / np.abs(theirs[finite])
    print(f"one generation      project {ours_median * 1000:.1f} ms (median of 5), "
          f"python-control forced_response {control_time:.2f} s")
    print(f"ratio               {control_time / ours_median:.0f}x (target at least 50x); "
          f"objectives differ by {np.median(gaps):.2%} (median), {gaps.max():.2%} (largest)")


if __name__ == "__main__":
    main()
