"""Algorithms compared on one flight, on the delivered motion."""

import json
import math

import pytest

from aircraft.flight_model import InitialCondition
from aircraft.mock_model import MockFlightModel, MotionScript
from aircraft.units import G0
from pipeline.cueing.config import load_config
from pipeline.evaluate.comparison import compare
from pipeline.run.report import _comparison_table
from robot.cell import load_cell
from robot.model.kinematics import RobotModel

IC = InitialCondition(lat=0.7778, lon=0.4551, terrain_msl=95.7, heading=1.4655,
                      alt_agl=300.0, airspeed=50.0, ground=False)


@pytest.fixture(scope="module")
def runs():
    flight = MockFlightModel(MotionScript(lambda t: ((1.0 if t >= 0.5 else 0.0, 0.0, -G0),
                                                     (0.0, 0.0, 0.1 * math.sin(t)))))
    samples = [flight.start(IC)] + [flight.step(flight.trim_controls()) for _ in range(150)]
    return compare(samples, ("optimal", "mpc", "mpc+future"), load_config(),
                   RobotModel(load_cell()), judged=("x", "yaw"))


def test_each_algorithm_is_measured_against_the_optimal(runs):
    assert [r.algorithm for r in runs] == ["optimal", "mpc", "mpc+future"]
    assert runs[0].ratio_to_optimal == 1.0
    for r in runs:
        assert r.ratio_to_optimal == pytest.approx(r.total_sensed_error
                                                   / runs[0].total_sensed_error)
        assert set(r.correlation) == {"x", "yaw"}
        assert r.limit_violations == 0 and r.inside_collision_margin == 0
    assert runs[0].mpc is None and runs[1].mpc["braked"] == 0
    json.dumps([r.to_json() for r in runs])


def test_the_report_table_lists_every_algorithm(runs):
    table = _comparison_table(runs)
    assert table.count("<tr>") == 1 + len(runs)
    assert "mpc+future" in table
    assert _comparison_table(None) == ""
