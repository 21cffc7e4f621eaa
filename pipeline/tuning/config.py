"""The tuning configuration (``pipeline/data/tuning.toml``): the genetic algorithm's
parameters and the objective's weights, validated on load; a user file overrides any subset
of the keys, and errors name the file, the key and the line."""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from aircraft.toml_table import load_layered
from pipeline.errors import CueingConfigError
from pipeline.tuning.genetic import GAParams
from pipeline.tuning.objective import ObjectiveWeights

DEFAULT_TUNING = Path(str(resources.files("pipeline") / "data" / "tuning.toml"))


@dataclass(frozen=True)
class TuningConfig:
    ga: GAParams
    weights: ObjectiveWeights


def load_tuning(path: Path | None = None) -> TuningConfig:
    root = load_layered(DEFAULT_TUNING, path, CueingConfigError)
    g = root.table("ga")
    ga = GAParams(population=g.integer("population", 4, 10000),
                  crossover=g.number("crossover", 0, 1), mutation=g.number("mutation", 0, 1),
                  elite=g.number("elite", 0, 0.5), bound=g.number("bound", 0.01, 100.0),
                  generations=g.integer("generations", 0, 100000),
                  threshold=g.number("threshold", 0, 1e12),
                  initial_spread=g.number("initial_spread", 0, 2),
                  mutation_spread=g.number("mutation_spread", 0, 2),
                  seed=g.integer("seed", 0, 2**32 - 1))
    if ga.bound >= 1.0:
        raise g.error("bound", f"{ga.bound:g}: the genes live in [bound, 1/bound], which must "
                               "contain the LQR solution (every gene 1) and more: bound below 1")
    g.finish()
    o = root.table("objective")
    weights = ObjectiveWeights(**{name: o.number(name, 0, 1e9)
                                  for name in ObjectiveWeights.__dataclass_fields__})
    o.finish()
    root.finish()
    return TuningConfig(ga, weights)
