"""Shared fixtures of the command tests."""

import math

import pytest

from aircraft.csv_layout import write_csv
from aircraft.flight_model import InitialCondition
from aircraft.mock_model import MockFlightModel, MotionScript

IC = InitialCondition(lat=0.7778, lon=0.4551, terrain_msl=95.7, heading=1.4655,
                      alt_agl=300.0, airspeed=50.0, ground=False)


@pytest.fixture
def flight_csv(tmp_path):
    """Ten seconds of a gentle surge and pitch as an aircraft CSV."""
    model = MockFlightModel(MotionScript(lambda t: ((math.sin(0.5 * t), 0.0, -9.80665),
                                                    (0.0, 0.05 * math.sin(t), 0.0))))
    samples = [model.start(IC)] + [model.step(model.trim_controls()) for _ in range(600)]
    path = tmp_path / "flight.csv"
    write_csv(samples, path)
    return path
