"""The genetic algorithm of the thesis (§5.5, docs, cueing models: GA tuning), reproducible from a seed.

- Genes bounded to [r, 1/r] (r = 0.81); the first individual of the initial population is
  the LQR solution (all ones), the others perturbations of it (log-normal, clipped).
- Each generation: the elite (5 % of the population, at least one) passes unchanged; the
  others are bred from parents picked by fitness-proportional selection on rank-scaled
  fitness 1/√R (R = 1 for the best; an infeasible candidate has fitness 0): with the
  crossover rate a child mixes two parents gene by gene (scattered crossover), otherwise it
  copies one; then, with the mutation rate, some of its genes move by a log-normal step that
  shrinks over the generations.
- Stops after a number of generations, or as soon as the best objective is below a threshold.

Because the elite passes unchanged, the best objective never increases.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True, slots=True)
class GAParams:
    population: int = 60
    crossover: float = 0.78
    mutation: float = 0.25
    elite: float = 0.05
    bound: float = 0.81
    generations: int = 100
    threshold: float = 0.0
    initial_spread: float = 0.05
    mutation_spread: float = 0.08
    seed: int = 1


@dataclass
class GAResult:
    """best: the best genes; objective: theirs; history: per generation (best, mean of the
    feasible) objective, generation 0 being the initial population; final: the last
    population with its objectives, best first."""

    best: np.ndarray
    objective: float
    history: list[tuple[float, float]] = field(default_factory=list)
    final: tuple[np.ndarray, np.ndarray] | None = None

    @property
    def generations(self) -> int:
        return len(self.history) - 1


def _scaled_fitness(objective: np.ndarray) -> np.ndarray:
    """1/√rank for feasible candidates (rank 1 the lowest objective), 0 for the others."""
    order = np.argsort(objective, kind="stable")
    rank = np.empty(len(objective))
    rank[order] = np.arange(1, len(objective) + 1)
    return np.where(np.isfinite(objective), 1.0 / np.sqrt(rank), 0.0)


def _mean_feasible(objective: np.ndarray, feasible_below: float) -> float:
    finite = objective[objective < feasible_below]
    return float(finite.mean()) if finite.size else math.inf


def run_ga(evaluate: Callable[[np.ndarray], np.ndarray], genes: int, params: GAParams = GAParams(),
           progress: Callable[[int, float, float], None] | None = None,
           feasible_below: float = math.inf) -> GAResult:
    """Minimises ``evaluate`` (population (P, genes) → objectives (P,)) over genes in
    [bound, 1/bound]; ``progress(generation, best, mean)`` after each generation, the mean
    over the candidates scoring below ``feasible_below``."""
    rng = np.random.default_rng(params.seed)
    lo, hi = params.bound, 1.0 / params.bound
    size = params.population
    elite = max(1, int(math.ceil(params.elite * size)))
    population = np.exp(rng.normal(0.0, params.initial_spread, (size, genes)))
    population[0] = 1.0
    population = np.clip(population, lo, hi)
    objective = evaluate(population)
    best_index = int(np.argmin(objective))
    result = GAResult(population[best_index].copy(), float(objective[best_index]),
                      [(float(objective[best_index]), _mean_feasible(objective, feasible_below))])
    if progress:
        progress(0, *result.history[-1])
    for generation in range(1, params.generations + 1):
        if result.objective < params.threshold:
            break
        order = np.argsort(objective, kind="stable")
        children = [population[k].copy() for k in order[:elite]]
        elite_objective = objective[order[:elite]]
        fitness = _scaled_fitness(objective)
        if fitness.sum() <= 0:
            fitness = np.ones(size)
        probability = fitness / fitness.sum()
        spread = params.mutation_spread * (1.0 - (generation - 1) / max(params.generations, 1))
        spread = max(spread, 0.1 * params.mutation_spread)
        while len(children) < size:
            first, second = rng.choice(size, size=2, p=probability)
            if rng.random() < params.crossover:
                mask = rng.random(genes) < 0.5
                child = np.where(mask, population[first], population[second])
            else:
                child = population[first].copy()
            if rng.random() < params.mutation:
                moved = rng.random(genes) < max(1.0 / genes, 0.1)
                child = child * np.exp(np.where(moved, rng.normal(0.0, spread, genes), 0.0))
            children.append(np.clip(child, lo, hi))
        population = np.array(children)
        # The elite's objectives are known: only the new children are evaluated.
        objective = np.concatenate([elite_objective, evaluate(population[elite:])])
        best_index = int(np.argmin(objective))
        if objective[best_index] < result.objective:
            result.best, result.objective = population[best_index].copy(), float(objective[best_index])
        result.history.append((result.objective, _mean_feasible(objective, feasible_below)))
        if progress:
            progress(generation, *result.history[-1])
    order = np.argsort(objective, kind="stable")
    result.final = (population[order], objective[order])
    return result
