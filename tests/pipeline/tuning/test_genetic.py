"""The genetic algorithm: bounds, elitism (the best never gets worse), reproducibility."""

import numpy as np

from pipeline.tuning.genetic import GAParams, run_ga


def _bowl(target):
    def evaluate(population):
        return np.sum(np.log(population / target) ** 2, axis=1)
    return evaluate


def test_finds_the_minimum_inside_the_bounds_and_never_gets_worse():
    target = np.array([1.1, 0.9, 1.2, 0.85, 1.0])
    params = GAParams(population=30, generations=60, seed=3)
    result = run_ga(_bowl(target), 5, params)
    best = [b for b, _ in result.history]
    assert all(later <= earlier for earlier, later in zip(best, best[1:], strict=False))
    assert best[0] <= _bowl(target)(np.ones((1, 5)))[0]  # generation 0 holds the LQR solution
    assert result.objective < 0.1 * _bowl(target)(np.ones((1, 5)))[0]
    assert np.all(result.best >= 0.81) and np.all(result.best <= 1 / 0.81)


def test_same_seed_same_result_other_seed_other_result():
    target = np.array([1.15, 0.9, 1.05])
    params = GAParams(population=20, generations=15, seed=11)
    a, b = run_ga(_bowl(target), 3, params), run_ga(_bowl(target), 3, params)
    assert np.array_equal(a.best, b.best) and a.history == b.history
    c = run_ga(_bowl(target), 3, GAParams(population=20, generations=15, seed=12))
    assert not np.array_equal(a.best, c.best)


def test_infeasible_candidates_never_win_and_the_threshold_stops_early():
    def evaluate(population):
        score = np.sum((population - 1.0) ** 2, axis=1)
        return np.where(population[:, 0] > 1.05, np.inf, score)

    result = run_ga(evaluate, 2, GAParams(population=16, generations=30, seed=2))
    assert result.best[0] <= 1.05 and np.isfinite(result.objective)
    early = run_ga(_bowl(np.ones(2)), 2, GAParams(population=8, generations=50, threshold=1e-3))
    assert early.generations == 0  # the LQR solution is already below the threshold
