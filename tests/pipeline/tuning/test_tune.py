"""GA tuning end to end on cruise-1c and landing-2a, held out takeoff-rotation; the command
and its bad inputs."""

import dataclasses
import json
import math

import numpy as np
import pytest

from aircraft.csv_layout import write_csv
from pipeline.cli.main import main
from pipeline.cueing.config import load_config
from pipeline.cueing.washouts.filter_set import FilterSet
from pipeline.cueing.washouts.optimal import OptimalWashout
from pipeline.tuning.config import load_tuning
from pipeline.tuning.objective import INFEASIBLE, PopulationObjective
from pipeline.tuning.tune import PopulationEvaluator, settling_time, tune, tuning_input

GENERATIONS = 50


@pytest.fixture(scope="module")
def setup(fly_jsbsim):
    config = load_config()
    base = FilterSet.from_optimal(OptimalWashout(config.optimal))
    minimum = settling_time(base)
    inputs = [tuning_input(name, fly_jsbsim(name).samples, config, minimum)
              for name in ("cruise-1c", "landing-2a")]
    holdout = tuning_input("takeoff-rotation", fly_jsbsim("takeoff-rotation").samples, config,
                           minimum)
    return config, base, inputs, holdout


@pytest.fixture(scope="module")
def tuned(setup, tmp_path_factory):
    config, base, inputs, holdout = setup
    tuning = load_tuning()
    tuning = dataclasses.replace(tuning, ga=dataclasses.replace(tuning.ga, generations=GENERATIONS))
    outcome = tune(inputs, base, config, tuning)
    from pipeline.tuning.report import write_report

    directory = tmp_path_factory.mktemp("report")
    write_report(directory, inputs, holdout, base, outcome.filters, config)
    return outcome, json.loads((directory / "metrics.json").read_text()), directory


@pytest.mark.jsbsim
def test_the_best_objective_never_increases_and_ends_below_the_lqr_filter(tuned):
    outcome, _, _ = tuned
    best = [b for b, _ in outcome.result.history]
    assert all(later <= earlier for earlier, later in zip(best, best[1:], strict=False))
    assert outcome.result.objective < outcome.start_objective
    for _, before, after in outcome.per_input:
        assert after < before


@pytest.mark.jsbsim
def test_tuned_filter_keeps_correlation_and_workspace_on_its_inputs(tuned):
    _, table, _ = tuned
    for name in ("cruise-1c", "landing-2a"):
        lqr, ga = table[name]["LQR"], table[name]["GA"]
        assert ga["mean_perceived_correlation"] >= lqr["mean_perceived_correlation"]
        assert ga["peak_displacement_m"] <= lqr["peak_displacement_m"]


@pytest.mark.jsbsim
def test_held_out_input_no_worse_than_five_percent(tuned):
    """On the held-out take-off: perceived error, correlation and displacement no worse than
    the LQR filter's by 5 %; the rotation may grow, inside the workspace budget the objective
    weighs it in: with the re-tuned surge scaling the GA renders more of the take-off's
    sustained force by tilt (measured at 40, 50 and 60 generations: 10 to 20 % more peak
    rotation, 7.7° of an 18° pitch budget, for 8 to 15 % less perceived error)."""
    _, table, directory = tuned
    lqr, ga = table["takeoff-rotation"]["LQR"], table["takeoff-rotation"]["GA"]
    assert ga["total_perceived_rms_error"] <= 1.05 * lqr["total_perceived_rms_error"]
    assert ga["mean_perceived_correlation"] >= lqr["mean_perceived_correlation"] - 0.05 * abs(
        lqr["mean_perceived_correlation"])
    assert ga["peak_displacement_m"] <= 1.05 * lqr["peak_displacement_m"]
    budget = math.degrees(min(load_config().budget.rotation))
    assert ga["peak_rotation_deg"] <= budget
    if ga["peak_rotation_deg"] > 1.05 * lqr["peak_rotation_deg"]:
        assert ga["total_perceived_rms_error"] < 0.95 * lqr["total_perceived_rms_error"]
    assert len(list(directory.glob("*.png"))) == 3 and (directory / "report.md").is_file()


@pytest.mark.jsbsim
def test_same_seed_same_result_and_workers_do_not_change_it(setup):
    config, base, inputs, _ = setup
    tuning = load_tuning()
    tuning = dataclasses.replace(tuning, ga=dataclasses.replace(tuning.ga, generations=3, seed=5))
    one = tune(inputs[:1], base, config, tuning, workers=1)
    two = tune(inputs[:1], base, config, tuning, workers=2)
    again = tune(inputs[:1], base, config, tuning, workers=1)
    assert np.array_equal(one.result.best, again.result.best)
    assert np.array_equal(one.result.best, two.result.best)
    assert one.result.history == two.result.history


@pytest.mark.jsbsim
def test_out_of_budget_candidates_rank_behind_and_unstable_ones_score_inf(setup):
    config, base, inputs, _ = setup
    objective = PopulationObjective(base, inputs[0].u, inputs[0].dt, budget=config.budget,
                                    tilt_rate_limit=config.tilt_rate_limit)
    tight = PopulationObjective(base, inputs[0].u, inputs[0].dt,
                                budget=dataclasses.replace(config.budget, displacement=(0.01,) * 3),
                                tilt_rate_limit=config.tilt_rate_limit)
    ones = np.ones((1, base.genes))
    assert objective.evaluate(ones)[0] < INFEASIBLE <= tight.evaluate(ones)[0] < math.inf
    wild = np.ones((1, base.genes))
    slots = base.gene_slots()
    first_den = next(g for g, (_, part, _) in enumerate(slots) if part == "den")
    wild[0, first_den] = 1e6  # far outside the bounds: the filter goes unstable or useless
    assert objective.evaluate(wild)[0] > objective.evaluate(ones)[0]
    with PopulationEvaluator([objective], workers=2) as evaluate:
        population = np.vstack([ones, ones * 0.95, ones * 1.05, ones])
        assert np.array_equal(evaluate(population), objective.evaluate(population))


@pytest.mark.jsbsim
def test_tune_and_cue_commands(fly_jsbsim, tmp_path, capsys):
    csv = tmp_path / "cruise.csv"
    write_csv(fly_jsbsim("cruise-1c").samples, csv)
    out = tmp_path / "ga.toml"
    assert main(["tune", str(csv), "--generations", "2", "--seed", "3", "--out", str(out),
                 "--sequential"]) == 0
    assert "objective" in capsys.readouterr().out and out.is_file()
    assert main(["cue", str(csv), "--algo", "ga", "--filter", str(out),
                 "--out", str(tmp_path / "cues.csv")]) == 0
    assert "ga washout" in capsys.readouterr().out


@pytest.mark.jsbsim
def test_bad_inputs_give_one_line_and_exit_2(fly_jsbsim, tmp_path, capsys):
    samples = fly_jsbsim("cruise-1c").samples
    short = tmp_path / "short.csv"
    write_csv(samples[:300], short)  # 5 s: shorter than the filters' settling time
    nan = tmp_path / "nan.csv"
    write_csv(samples, nan)
    lines = nan.read_text().splitlines()
    cells = lines[200].split(",")
    cells[2] = "nan"
    lines[200] = ",".join(cells)
    nan.write_text("\n".join(lines) + "\n")
    unstable = tmp_path / "unstable.toml"
    text = FilterSet.from_optimal(OptimalWashout()).to_toml()
    unstable.write_text(text.replace("den = [1.0,", "den = [-1.0,", 1))
    bounds = tmp_path / "bounds.toml"
    bounds.write_text("[ga]\nbound = 1.2\n")
    good = tmp_path / "good.csv"
    write_csv(samples, good)
    out = str(tmp_path / "x.toml")
    for argv, message in (
        (["tune", str(short), "--out", out], "settling time"),
        (["tune", str(nan), "--out", out], "nan"),
        (["tune", str(good), "--filter", str(unstable), "--out", out], "unstable"),
        (["tune", str(good), "--tuning", str(bounds), "--out", out], "LQR solution"),
    ):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert message in err and len(err.splitlines()) == 1, err


@pytest.mark.jsbsim
def test_a_dask_cluster_evaluates_populations_row_for_row(setup):
    """The population on two Dask workers: the same objectives as in this process."""
    from distributed import Client, LocalCluster

    from pipeline.tuning.tune import DaskPopulationEvaluator

    config, base, inputs, _ = setup
    objective = PopulationObjective(base, inputs[0].u, inputs[0].dt, budget=config.budget,
                                    tilt_rate_limit=config.tilt_rate_limit)
    ones = np.ones((1, base.genes))
    population = np.vstack([ones, ones * 0.95, ones * 1.05, ones * 0.9, ones])
    with LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1",
                      dashboard_address=None) as cluster, Client(cluster) as client, \
            DaskPopulationEvaluator([objective], client) as evaluate:
        assert np.array_equal(evaluate(population), objective.evaluate(population))
