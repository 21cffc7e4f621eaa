"""Cueing real JSBSim flights: the LROP circuit and the cruise sequence, both algorithms."""

import dataclasses
import math

import numpy as np
import pytest

from pipeline.cueing.config import load_config
from pipeline.cueing.metrics import evaluate
from pipeline.cueing.washouts.registry import ALGORITHMS, make_stage

pytestmark = pytest.mark.jsbsim


@pytest.fixture(scope="module")
def config():
    return load_config()


@pytest.fixture(scope="module")
def cued(fly_jsbsim, config):
    out = {}
    for scenario in ("lrop-08r-circuit", "cruise-1c"):
        samples = fly_jsbsim(scenario).samples
        for algo in ALGORITHMS:
            series = make_stage(algo, config).run(samples)
            metrics = evaluate(series, config.vestibular.thresholds, config.budget,
                               config.tilt_rate_limit, 1 / 60)
            out[scenario, algo] = series, metrics
    return out


@pytest.mark.parametrize("scenario", ["lrop-08r-circuit", "cruise-1c"])
@pytest.mark.parametrize("algo", ALGORITHMS)
def test_cues_and_metrics_are_produced(cued, scenario, algo):
    series, metrics = cued[scenario, algo]
    assert len(series) == metrics.frames > 2000
    for name in ("position", "attitude", "f_simulator", "sensed_simulator"):
        assert np.isfinite(getattr(series, name)).all()
    for channel in metrics.channels.values():
        assert all(math.isfinite(v) for v in dataclasses.astuple(channel))
    assert not series.held.any() and metrics.events == ()


@pytest.mark.parametrize("scenario", ["lrop-08r-circuit", "cruise-1c"])
@pytest.mark.parametrize("algo", ALGORITHMS)
def test_tilt_rate_never_above_its_limit(cued, config, scenario, algo):
    series, metrics = cued[scenario, algo]
    assert np.abs(series.tilt_rate).max() <= config.tilt_rate_limit * (1 + 1e-9)
    assert metrics.workspace.time_above_tilt_rate_limit_s == 0.0


def test_optimal_keeps_the_circuit_inside_the_budget(cued):
    _, metrics = cued["lrop-08r-circuit", "optimal"]
    assert metrics.workspace.inside_budget


@pytest.mark.parametrize("scenario", ["lrop-08r-circuit", "cruise-1c"])
def test_optimal_total_error_no_larger_than_classical(cued, scenario):
    """The optimal filter's total sensed error (threshold units) is no larger than the
    classical filter's, with no more head displacement."""
    _, optimal = cued[scenario, "optimal"]
    _, classical = cued[scenario, "classical"]
    assert optimal.total_perceived_rms_error <= classical.total_perceived_rms_error
    assert max(optimal.workspace.peak_displacement_m) <= max(
        classical.workspace.peak_displacement_m)


def test_optimal_keeps_the_cruise_inside_the_budget(cued):
    _, metrics = cued["cruise-1c", "optimal"]
    assert metrics.workspace.inside_budget


def test_rotation_weight_buys_rotational_cues(fly_jsbsim, config):
    """Raising the canal weight of the rotational column (rotation_q_scale) raises the
    correlation of the sensed roll cues on cruise-1c to 0.85 and above."""
    import dataclasses

    from pipeline.cueing.washouts.optimal import OptimalParams

    weights = dict(config.optimal.weights)
    for channel in ("surge-pitch", "sway-roll"):
        weights[channel] = dataclasses.replace(weights[channel], rotation_q_scale=100.0)
    boosted = dataclasses.replace(config, optimal=OptimalParams(weights, config.vestibular))
    samples = fly_jsbsim("cruise-1c").samples
    rho = {}
    for name, cfg in (("default", config), ("boosted", boosted)):
        series = make_stage("optimal", cfg).run(samples)
        metrics = evaluate(series, cfg.vestibular.thresholds, cfg.budget, cfg.tilt_rate_limit,
                           1 / 60)
        rho[name] = metrics.channels["roll"].perceived_correlation
    assert rho["boosted"] >= 0.85 > rho["default"]
