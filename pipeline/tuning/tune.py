"""Tuning the optimal washout with the genetic algorithm, on one or more recordings.

Each input (a recorded run or an aircraft CSV) is conditioned and scaled as the cueing stage
does it; the objective of a candidate is the mean of its objectives on the inputs. The
starting filter set is the LQR design of the cueing configuration, or a filter file.
"""

from __future__ import annotations

import math
import multiprocessing
import os
import time
from dataclasses import dataclass

import numpy as np
from scipy.signal import step

from aircraft.sample import SAMPLE_FIELDS, AircraftSample
from pipeline.cueing.config import CueingConfig
from pipeline.cueing.metrics import CueMetrics
from pipeline.cueing.vestibular import AXES
from pipeline.cueing.washouts.filter_set import FilterSet
from pipeline.errors import CueInputError, FilterDesignError
from pipeline.tuning.config import TuningConfig
from pipeline.tuning.genetic import GAResult, run_ga
from pipeline.tuning.objective import INFEASIBLE, PopulationObjective

SETTLING_BAND = 0.05
"""A W_ij has settled once its step response stays within this fraction of its peak."""


@dataclass(frozen=True)
class TuningInput:
    """One input of the tuning: its name, the conditioned, scaled cue input u (N, 6) and the
    frame period dt [s]."""

    name: str
    samples: list[AircraftSample]
    u: np.ndarray
    dt: float

    @property
    def duration(self) -> float:
        return (len(self.u) - 1) * self.dt


def settling_time(filters: FilterSet, horizon: float = 600.0) -> float:
    """The longest settling time [s] of the step responses of the W_ij."""
    t = np.linspace(0.0, horizon, int(horizon * 20) + 1)
    longest = 0.0
    for _, _, _, tf in filters.cells():
        _, y = step((tf.num, tf.den), T=t)
        outside = np.flatnonzero(np.abs(y - y[-1]) > SETTLING_BAND * max(np.abs(y).max(), 1e-12))
        longest = max(longest, float(t[outside[-1]]) if outside.size else 0.0)
    return longest


def tuning_input(name: str, samples: list[AircraftSample], config: CueingConfig,
                 minimum_s: float) -> TuningInput:
    """The cue input of a recording; refuses non-finite values and inputs shorter than
    ``minimum_s`` [s] with a :class:`CueInputError` (one line)."""
    from pipeline.cueing.washouts.registry import make_stage

    for k, s in enumerate(samples):
        for f in SAMPLE_FIELDS:
            value = getattr(s, f)
            if isinstance(value, float) and not math.isfinite(value):
                raise CueInputError(f"{name}: frame {k} (t={s.t:.3f} s): {f} is {value}; "
                                    "tuning needs a clean input")
    if len(samples) < 2:
        raise CueInputError(f"{name}: {len(samples)} sample(s); tuning needs a recording")
    dt = float(np.median(np.diff([s.t for s in samples])))
    duration = samples[-1].t - samples[0].t
    if duration < minimum_s:
        raise CueInputError(f"{name}: {duration:.1f} s is shorter than the filters' settling time "
                            f"({minimum_s:.1f} s)")
    stage = make_stage("optimal", config, dt)
    # Settled on the first sample, as the stage's own run starts (the band limit included).
    stage.conditioner.reset(samples[0])
    cue_input, _, _ = stage.conditioner.run(samples)
    return TuningInput(name, samples, config.scaling.apply(cue_input), dt)


_OBJECTIVES: list[PopulationObjective] = []
"""The objectives a worker process evaluates (inherited from the parent when it forks)."""


def combine(objectives: np.ndarray) -> np.ndarray:
    """One objective per candidate from its objectives on each input (inputs × P): their
    mean, or, if it leaves the budget on any input, INFEASIBLE plus the sum of how far."""
    objectives = np.atleast_2d(objectives)
    outside = objectives >= INFEASIBLE
    excess = np.where(outside, objectives - INFEASIBLE, 0.0).sum(axis=0)
    return np.where(outside.any(axis=0), INFEASIBLE + excess, objectives.mean(axis=0))


def _evaluate(population: np.ndarray) -> np.ndarray:
    return combine(np.array([o.evaluate(population) for o in _OBJECTIVES]))


class PopulationEvaluator:
    """Evaluates a population on every input, split over ``workers`` processes (forked, so
    they share the inputs and the compiled kernels); the results are the same as in one
    process, row for row."""

    def __init__(self, objectives: list[PopulationObjective], workers: int = 1):
        self.objectives = objectives
        self.workers = max(1, workers)
        self._pool = None

    def __enter__(self) -> "PopulationEvaluator":
        global _OBJECTIVES
        _OBJECTIVES = self.objectives
        if self.workers > 1 and "fork" in multiprocessing.get_all_start_methods():
            self._pool = multiprocessing.get_context("fork").Pool(self.workers)
        return self

    def __exit__(self, *exc) -> None:
        if self._pool is not None:
            self._pool.terminate()
            self._pool.join()
            self._pool = None

    def __call__(self, population: np.ndarray) -> np.ndarray:
        if self._pool is None or len(population) < 2 * self.workers:
            return _evaluate(population)
        chunks = np.array_split(population, self.workers)
        return np.concatenate(self._pool.map(_evaluate, chunks))


def _evaluate_with(objectives: list[PopulationObjective], population: np.ndarray) -> np.ndarray:
    return combine(np.array([o.evaluate(population) for o in objectives]))


class DaskPopulationEvaluator:
    """Evaluates a population on every input on the workers of a Dask ``client``: the
    objectives sent to every worker once, each generation split into one chunk a worker;
    the results are the same as in one process, row for row."""

    def __init__(self, objectives: list[PopulationObjective], client):
        self.objectives = objectives
        self.client = client
        self._remote = None

    def __enter__(self) -> "DaskPopulationEvaluator":
        self._remote = self.client.scatter([self.objectives], broadcast=True)[0]
        return self

    def __exit__(self, *exc) -> None:
        if self._remote is not None:
            self._remote.release()
            self._remote = None

    def __call__(self, population: np.ndarray) -> np.ndarray:
        workers = max(1, len(self.client.scheduler_info()["workers"]))
        chunks = [c for c in np.array_split(population, workers) if len(c)]
        futures = [self.client.submit(_evaluate_with, self._remote, chunk, pure=False)
                   for chunk in chunks]
        return np.concatenate(self.client.gather(futures))


@dataclass
class TuningOutcome:
    result: GAResult
    filters: FilterSet
    start_objective: float
    seconds: float
    per_input: list[tuple[str, float, float]]
    """Per input: (name, objective of the starting filters, of the tuned filters)."""


def tune(inputs: list[TuningInput], base: FilterSet, config: CueingConfig, tuning: TuningConfig,
         progress=None, workers: int | None = None, client=None) -> TuningOutcome:
    """Runs the genetic algorithm from ``base`` on ``inputs``, evaluating each generation on
    the workers of the Dask ``client``, or without one over ``workers`` processes (default:
    one per core, at most two)."""
    if not base.stable:
        raise FilterDesignError("the starting filter set is unstable")
    objectives = [PopulationObjective(base, item.u, item.dt, tuning.weights, config.budget,
                                      config.vestibular, config.tilt_rate_limit)
                  for item in inputs]

    ones = np.ones((1, base.genes))
    for objective in objectives:
        objective.cap_displacement()  # the tuned filter must not reach further than the start
    start = float(combine(np.array([o.evaluate(ones) for o in objectives]))[0])
    if not math.isfinite(start):
        raise FilterDesignError("the starting filter set cannot be evaluated on these inputs")
    workers = min(2, os.cpu_count() or 1) if workers is None else workers
    began = time.perf_counter()
    evaluator = (PopulationEvaluator(objectives, workers) if client is None
                 else DaskPopulationEvaluator(objectives, client))
    with evaluator as evaluate:
        result = run_ga(evaluate, base.genes, tuning.ga, progress, feasible_below=INFEASIBLE)
    seconds = time.perf_counter() - began
    if result.objective >= INFEASIBLE:
        raise FilterDesignError(f"no candidate in {result.generations} generations kept inside "
                                "the workspace budget on every input")
    # The objective models the cueing stage linearly; the candidates are checked, best
    # first, with the cueing stage itself: a tuned filter may not lower the mean sensed
    # correlation nor lengthen the peak head displacement on any tuning input.
    reference = [_summary(item, None, config) for item in inputs]
    population, scores = result.final
    for genes, score in zip(population[:VERIFIED], scores[:VERIFIED], strict=True):
        if score >= INFEASIBLE:
            break
        filters = base.with_genes(genes)
        if all(_keeps(_summary(item, filters, config), lqr)
               for item, lqr in zip(inputs, reference, strict=True)):
            break
    else:
        genes = None
    if genes is None or score >= INFEASIBLE:
        raise FilterDesignError(f"none of the {VERIFIED} best candidates kept the LQR filter's "
                                "correlation and head displacement on every input in the "
                                "cueing stage (more generations, or other weights, may)")
    result.best, result.objective = genes.copy(), float(score)
    per_input = [(item.name, float(o.evaluate(ones)[0]), float(o.evaluate(genes[None])[0]))
                 for item, o in zip(inputs, objectives, strict=True)]
    return TuningOutcome(result, base.with_genes(genes), start, seconds, per_input)


VERIFIED = 10
"""How many of the final population's best candidates are checked in the cueing stage."""


def _summary(item: TuningInput, filters: FilterSet | None, config: CueingConfig) -> dict:
    from pipeline.cueing.metrics import evaluate
    from pipeline.cueing.washouts.registry import make_stage

    stage = make_stage("optimal" if filters is None else "ga", config, item.dt, filters=filters)
    series = stage.run(item.samples)
    return summary(evaluate(series, config.vestibular.thresholds, config.budget,
                            config.tilt_rate_limit, item.dt))


def _keeps(tuned: dict, lqr: dict) -> bool:
    return (tuned["mean_perceived_correlation"] >= lqr["mean_perceived_correlation"]
            and tuned["peak_displacement_m"] <= lqr["peak_displacement_m"])


def summary(metrics: CueMetrics) -> dict:
    """The numbers a tuning report compares, from :func:`pipeline.cueing.metrics.evaluate`."""
    channels, workspace = metrics.channels, metrics.workspace
    return {
        "total_perceived_rms_error": metrics.total_perceived_rms_error,
        "mean_perceived_correlation": metrics.mean_perceived_correlation(),
        **{f"perceived_correlation_{a}": channels[a].perceived_correlation for a in AXES},
        "peak_displacement_m": max(workspace.peak_displacement_m),
        "peak_rotation_deg": math.degrees(max(workspace.peak_rotation_rad)),
    }
