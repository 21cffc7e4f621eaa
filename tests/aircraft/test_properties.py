"""Every JSBSim property robocue uses exists in every supported aircraft.

JSBSim silently creates a property that is written with a typo, so this is the only place
such a typo would show.
"""

import pytest

from aircraft import properties as prop
from aircraft.catalog import aircraft_profile, supported_aircraft
from aircraft.jsbsim_model import JSBSimFlightModel

pytestmark = pytest.mark.jsbsim


def _expected(name: str) -> list[str]:
    profile = aircraft_profile(name)
    names = [*prop.SAMPLE_PROPERTIES, *prop.CONTROL_PROPERTIES, *prop.IC_PROPERTIES,
             prop.ALL_ENGINES_RUNNING, *prop.engine_properties(profile.engines)]
    if profile.piston:
        names += prop.PISTON_START_PROPERTIES
    if profile.has_flaps:
        names.append(prop.FLAP_CMD)
    if profile.retractable_gear:
        names.append(prop.GEAR_CMD)
    return names


@pytest.mark.parametrize("aircraft", supported_aircraft())
def test_every_property_exists(aircraft):
    """Each property name read or written for this aircraft is already in its property tree."""
    model = JSBSimFlightModel(aircraft)
    try:
        missing = [name for name in _expected(aircraft) if not model.property_exists(name)]
    finally:
        model.close()
    assert missing == []


def test_a_typo_would_be_caught():
    """The existence check really distinguishes: a misspelt name is reported missing."""
    model = JSBSimFlightModel("c172p")
    try:
        assert model.property_exists(prop.ELEVATOR_CMD)
        assert not model.property_exists("fcs/elevator-cmd-nrom")
    finally:
        model.close()


@pytest.mark.parametrize("aircraft", supported_aircraft())
def test_engine_count_matches_the_model(aircraft):
    """The profile declares exactly the engines the JSBSim model has."""
    engines = aircraft_profile(aircraft).engines
    model = JSBSimFlightModel(aircraft)
    try:
        assert model.property_exists(prop.ENGINE_THRUST.format(i=engines - 1))
        assert not model.property_exists(prop.ENGINE_THRUST.format(i=engines))
    finally:
        model.close()
