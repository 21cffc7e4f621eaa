"""Batch evaluation: a two-worker local Dask cluster gives the numbers a sequential run gives,
a worker that dies has its cell run again, a cell that fails is reported and the others
are not lost."""

import json
import math
import os
from pathlib import Path

import pytest

from aircraft.csv_layout import write_csv
from aircraft.flight_model import InitialCondition
from aircraft.mock_model import MockFlightModel, MotionScript
from pipeline.evaluate.batch import (
    EvaluationCell,
    FlightSource,
    evaluate_cell,
    local_client,
    matrix,
    run_on_dask,
    run_sequential,
)

IC = InitialCondition(lat=0.7778, lon=0.4551, terrain_msl=95.7, heading=1.4655,
                      alt_agl=300.0, airspeed=50.0, ground=False)
DIE_ONCE = "ROBOCUE_TEST_DIE_ONCE"


def _write_flight(path, surge: float = 2.0):
    """Ten seconds of surge and pitch (a recording as a CSV: no flight model to fly)."""
    model = MockFlightModel(MotionScript(lambda t: ((surge * math.sin(0.8 * t), 0.0, -9.80665),
                                                    (0.0, 0.1 * math.sin(1.3 * t), 0.0))))
    samples = [model.start(IC)] + [model.step(model.trim_controls()) for _ in range(600)]
    write_csv(samples, path)
    return path


@pytest.fixture(scope="module")
def flight_csv(tmp_path_factory):
    return _write_flight(tmp_path_factory.mktemp("evaluation") / "flight.csv")


@pytest.fixture(scope="module")
def marker(tmp_path_factory):
    """The file whose absence makes the dying task end its worker (set before the cluster
    starts, so its workers inherit it)."""
    path = tmp_path_factory.mktemp("die") / "died"
    os.environ[DIE_ONCE] = str(path)
    yield path
    os.environ.pop(DIE_ONCE, None)


@pytest.fixture(scope="module")
def client(marker):
    with local_client(2) as client:
        yield client


def dies_once(cell, flown=None):
    """Ends its worker process the first time it runs (no exception: the process is gone),
    then evaluates the cell."""
    marker = Path(os.environ[DIE_ONCE])
    if not marker.exists():
        marker.write_text("died")
        os._exit(1)
    return evaluate_cell(cell, flown)


def _fidelity(results):
    """Every measure but the wall-clock ones, as text (a correlation of a still channel is
    NaN, which equals nothing)."""
    return [json.dumps({k: v for k, v in r.to_json().items() if k not in ("frame_ms", "mpc")},
                       sort_keys=True) for r in results]


def test_a_two_worker_cluster_gives_the_sequential_numbers(flight_csv, client):
    cells = matrix([FlightSource("recording", str(flight_csv))], ["classical", "optimal"])
    sequential = run_sequential(cells)
    distributed = run_on_dask(cells, client)
    assert all(r.error is None for r in sequential + distributed)
    assert _fidelity(distributed) == _fidelity(sequential)
    assert sequential[1].measures["ratio_to_optimal"] == 1.0
    assert 0 < sequential[0].measures["total_sensed_error"]


def test_a_cell_that_fails_is_reported_and_the_others_kept(flight_csv, client, tmp_path):
    missing = tmp_path / "no-such.csv"
    cells = [EvaluationCell(FlightSource("recording", str(flight_csv)), "optimal"),
             EvaluationCell(FlightSource("recording", str(missing)), "optimal"),
             EvaluationCell(FlightSource("recording", str(flight_csv)), "classical")]
    results = run_on_dask(cells, client)
    assert [r.cell for r in results] == cells
    assert results[0].error is None and results[2].error is None
    assert results[1].measures is None and "no-such.csv" in results[1].error
    assert results[2].measures["ratio_to_optimal"] > 0


def test_a_worker_that_dies_has_its_cell_run_again(flight_csv, client, marker):
    cells = [EvaluationCell(FlightSource("recording", str(flight_csv)), "optimal")]
    results = run_on_dask(cells, client, task=dies_once)
    assert marker.exists()  # a worker died
    assert results[0].error is None and results[0].measures["total_sensed_error"] > 0
    assert _fidelity(results) == _fidelity(run_sequential(cells))


def test_a_file_changed_between_evaluations_on_one_cluster_is_read_again(client, tmp_path):
    """A cluster outlives an evaluation: the second evaluation of a rewritten recording and
    configuration measures the new ones."""
    flight, cueing = _write_flight(tmp_path / "f.csv"), tmp_path / "cueing.toml"
    cueing.write_text("")
    cells = [EvaluationCell(FlightSource("recording", str(flight)), "optimal", str(cueing))]
    first = run_on_dask(cells, client)[0].measures["total_sensed_error"]
    _write_flight(flight, surge=4.0)
    second = run_on_dask(cells, client)[0].measures["total_sensed_error"]
    assert second != first
    assert second == run_sequential(cells)[0].measures["total_sensed_error"]
    cueing.write_text("[vestibular]\n")  # a configuration rewritten: read again (its stamp)
    assert run_on_dask(cells, client)[0].error is None
