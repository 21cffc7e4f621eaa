"""Shared fixtures: flights that several tests look at are flown once per session. The
tests' own processes run numpy's BLAS on one thread, as robocue's commands do
(:mod:`pipeline.cli`), so that what they compute against a command's output is computed the
same way, and two test workers do not oversubscribe two cores."""

from __future__ import annotations

import os

for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

import pytest  # noqa: E402

from aircraft.flight import FlightResult, fly  # noqa: E402
from aircraft.scenario import load_scenario  # noqa: E402

SLOW = ("hil", "browser", "jsbsim")
"""Markers of the tests that start processes, fly JSBSim or drive a browser."""


def pytest_collection_modifyitems(items):
    """The slow tests first: spread over the test workers, they overlap the quick ones
    instead of ending the run alone (the order within each kind is kept)."""
    items.sort(key=lambda item: not any(item.get_closest_marker(m) for m in SLOW))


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
