"""Batch evaluation (``robocue evaluate``): a matrix of flights (shipped scenarios and
recordings) × cueing algorithms × cueing configurations, each cell through the chain in one
process and measured on the delivered motion (:func:`pipeline.evaluate.comparison.compare_one`),
on a Dask cluster or in this process.

A cell is independent of the others and deterministic (the flight model and the chain run
offline, on simulated time), so a cluster gives the numbers a sequential run gives; only the
cost per frame, a wall-clock measure, differs. On a cluster each flight is flown once, as a
task its cells take. A worker keeps the robot model, the configurations and the filter files
it has read for the cells that follow, keyed by each file's path, size and modification time
(a cluster outlives one evaluation; an edited file is read again). A cell that raises is
reported with its error (the others go on); a worker that dies is replaced and its tasks run
again by the scheduler (its allowed failures, 3 by default) before the cell is reported as
failed.
"""

from __future__ import annotations

import os
import uuid
from collections.abc import Callable, Iterable
from contextlib import contextmanager
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from pipeline.evaluate.comparison import compare_one


@dataclass(frozen=True, order=True)
class FlightSource:
    """A shipped scenario (by name, or a scenario file by its absolute path) or a recorded
    run (a run database or an aircraft CSV, by its absolute path); ``label`` as the user
    named it (None: the name)."""

    kind: str  # "scenario" or "recording"
    name: str
    given: str | None = None

    @property
    def label(self) -> str:
        return self.given or self.name


@dataclass(frozen=True)
class EvaluationCell:
    """One cell of the matrix: a flight, an algorithm (``mpc+future``: the MPC on the
    flight's known future) and a cueing configuration file (None: the shipped one); the
    cell file and the ga filter file every cell shares."""

    flight: FlightSource
    algorithm: str
    cueing: str | None = None
    cell_file: str | None = None
    filter_file: str | None = None
    cueing_label: str | None = None

    @property
    def configuration(self) -> str:
        """The configuration as the user named it ("shipped" without one)."""
        return self.cueing_label or self.cueing or "shipped"


@dataclass
class CellResult:
    """A cell's measures (:class:`pipeline.evaluate.comparison.ComparedRun` as JSON, with the
    ratio to the optimal washout's on the same flight and configuration), or its error."""

    cell: EvaluationCell
    measures: dict | None = None
    error: str | None = None

    def to_json(self) -> dict:
        return {"flight": self.cell.flight.label, "kind": self.cell.flight.kind,
                "algorithm": self.cell.algorithm, "configuration": self.cell.configuration,
                "error": self.error, **(self.measures or {})}


def matrix(flights: Iterable[FlightSource], algorithms: Iterable[str],
           configurations: Iterable[str | None] = (None,), cell_file: str | None = None,
           filter_file: str | None = None,
           labels: Iterable[str | None] | None = None) -> list[EvaluationCell]:
    """Every flight × algorithm × configuration, flight-major; ``labels``: the
    configurations as the user named them."""
    algorithms, configurations = list(algorithms), list(configurations)
    labels = list(labels) if labels is not None else [None] * len(configurations)
    return [EvaluationCell(f, a, c, cell_file, filter_file, label)
            for f in flights for c, label in zip(configurations, labels, strict=True)
            for a in algorithms]


# -- one cell, in whichever process runs it --------------------------------------------------

def fly_flight(source: FlightSource) -> tuple[tuple, tuple[str, ...]]:
    """(samples, judged channels) of a flight, flown (JSBSim) or read; on a cluster a task
    of its own, so that each flight is flown once whichever workers run its cells."""
    if source.kind == "scenario":
        from aircraft.flight import fly
        from aircraft.jsbsim_model import JSBSimFlightModel
        from aircraft.scenario import load_scenario

        scenario = load_scenario(source.name)
        samples: list = []
        fly(scenario, JSBSimFlightModel, on_frame=lambda s, _phase: samples.append(s))
        return tuple(samples), tuple(scenario.judged_on)
    path = Path(source.name)
    if path.suffix.lower() == ".csv":
        from aircraft.csv_layout import read_csv

        # Non-finite values are the cueing's to guard (hold, return to neutral, event).
        return tuple(read_csv(path, allow_non_finite=True)), ()
    from aircraft.recording import read_run

    return tuple(read_run(path)[1]), ()


def _stamp(path: str | None) -> tuple:
    """A file's cache key: its path, size and modification time (an edited file is read
    again by a worker that read it before)."""
    if path is None:
        return (None, 0, 0)
    stat = os.stat(path)
    return (path, stat.st_size, stat.st_mtime_ns)


@lru_cache(maxsize=4)
def _model_of(stamp: tuple):
    from robot.model.kinematics import RobotModel
    from robot.model.neutral_check import load_checked_cell

    return RobotModel(load_checked_cell(Path(stamp[0]) if stamp[0] else None))


@lru_cache(maxsize=8)
def _config_of(stamp: tuple):
    from pipeline.cueing.config import load_config

    return load_config(Path(stamp[0]) if stamp[0] else None)


@lru_cache(maxsize=4)
def _filters_of(stamp: tuple):
    if not stamp[0]:
        return None
    from pipeline.cueing.washouts.ga import load_tuned_filters

    return load_tuned_filters(Path(stamp[0]))


def forget_loaded() -> None:
    """Forget the robot models, configurations and filter files this process has read for
    earlier cells: the next cell reads them afresh, as a new worker would."""
    for cache in (_model_of, _config_of, _filters_of):
        cache.cache_clear()


def evaluate_cell(cell: EvaluationCell, flown: tuple | None = None) -> CellResult:
    """The cell through the chain, measured on the delivered motion (``flown``: its flight's
    samples and judged channels, flown here when None); an error of the cell itself (a bad
    file, a fault of the chain) is its result, not raised."""
    try:
        samples, judged = fly_flight(cell.flight) if flown is None else flown
        run = compare_one(list(samples), cell.algorithm, _config_of(_stamp(cell.cueing)),
                          _model_of(_stamp(cell.cell_file)),
                          _filters_of(_stamp(cell.filter_file)), judged)
    except Exception as exc:  # reported in the table; the other cells go on
        return CellResult(cell, error=f"{type(exc).__name__}: {exc}")
    return CellResult(cell, run.to_json())


# -- the executors -----------------------------------------------------------------------------

def run_sequential(cells: list[EvaluationCell], progress: Callable[[int], None] | None = None,
                   task: Callable[..., CellResult] = evaluate_cell) -> list[CellResult]:
    """Every cell in this process, in order, each flight flown once."""
    flown: dict[FlightSource, tuple | BaseException] = {}
    results = []
    for k, cell in enumerate(cells):
        if cell.flight not in flown:
            try:
                flown[cell.flight] = fly_flight(cell.flight)
            except Exception as exc:  # its cells report it
                flown[cell.flight] = exc
        flight = flown[cell.flight]
        results.append(CellResult(cell, error=f"{type(flight).__name__}: {flight}")
                       if isinstance(flight, BaseException) else task(cell, flight))
        if progress is not None:
            progress(k + 1)
    return with_ratios(results)


def run_on_dask(cells: list[EvaluationCell], client,
                progress: Callable[[int], None] | None = None,
                task: Callable[..., CellResult] = evaluate_cell) -> list[CellResult]:
    """Every cell as a task of the Dask ``client``, each flight flown once as a task its
    cells take, the longest flights first; the results in the cells' order (a cell whose
    flight failed, or whose worker died on every attempt, with that error)."""
    from distributed import as_completed

    batch = uuid.uuid4().hex  # keys unique on a cluster other runs share
    flights = sorted({c.flight for c in cells}, key=lambda f: -_length(f))
    rank = {f: len(flights) - k for k, f in enumerate(flights)}  # the longest first
    flown = {f: client.submit(fly_flight, f, pure=False, priority=rank[f],
                              key=f"robocue-flight-{batch}-{k}")
             for k, f in enumerate(flights)}
    futures = [client.submit(task, cell, flown[cell.flight], pure=False,
                             priority=rank[cell.flight], key=f"robocue-cell-{batch}-{k}")
               for k, cell in enumerate(cells)]
    index = {f.key: k for k, f in enumerate(futures)}
    results: list[CellResult | None] = [None] * len(cells)
    done = 0
    for future in as_completed(futures):
        k = index[future.key]
        try:
            results[k] = future.result()
        except Exception as exc:  # its worker died on every attempt, or its flight failed
            results[k] = CellResult(cells[k], error=f"{type(exc).__name__}: {exc}")
        done += 1
        if progress is not None:
            progress(done)
    for future in flown.values():
        future.release()
    return with_ratios([r for r in results if r is not None])


def _length(source: FlightSource) -> float:
    """A flight's expected length [s], to start the longest first (0 if unknown)."""
    if source.kind != "scenario":
        return 0.0
    from aircraft.errors import AircraftError
    from aircraft.scenario import load_scenario

    try:
        return float(load_scenario(source.name).nominal_duration)
    except AircraftError:  # an unreadable scenario fails in its own task, with its error
        return 0.0


@contextmanager
def local_client(workers: int):
    """A Dask client on a local cluster of ``workers`` processes, one thread each, on
    loopback, with no dashboard; the cluster and its workers end with the block, however it
    ends."""
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                      host="127.0.0.1", dashboard_address=None,
                      silence_logs=40) as cluster, Client(cluster) as client:
        yield client


def with_ratios(results: list[CellResult]) -> list[CellResult]:
    """Each cell's total sensed error over the optimal washout's on the same flight and
    configuration (None where that cell is missing or failed)."""
    optimal = {(r.cell.flight, r.cell.cueing): r.measures["total_sensed_error"]
               for r in results if r.cell.algorithm == "optimal" and r.measures}
    for r in results:
        if r.measures is None:
            continue
        base = optimal.get((r.cell.flight, r.cell.cueing))
        r.measures["ratio_to_optimal"] = (r.measures["total_sensed_error"] / base
                                          if base and base > 0 else None)
    return results

