"""Shared fixtures: flights that several tests look at are flown once per session."""

from __future__ import annotations

import pytest

from aircraft.flight import FlightResult, fly
from aircraft.scenario import load_scenario


def _jsbsim(name: str):
    from aircraft.jsbsim_model import JSBSimFlightModel

    return JSBSimFlightModel(name)


@pytest.fixture(scope="session")
def fly_jsbsim():
    """fly_jsbsim(scenario_name_or_path, recorder=None) -> FlightResult, cached by name."""
    cache: dict[str, FlightResult] = {}

    def run(name: str, recorder=None) -> FlightResult:
        if recorder is not None:
            return fly(load_scenario(name), _jsbsim, recorder=recorder)
        if name not in cache:
            cache[name] = fly(load_scenario(name), _jsbsim)
        return cache[name]

    return run
