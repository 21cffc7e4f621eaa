"""Scenario files: every shipped one loads; a malformed one is rejected with file, key, line."""

import textwrap

import pytest

from aircraft.errors import ConfigError, UnknownAircraft, UnknownScenario
from aircraft.guidance import LegsPhase
from aircraft.scenario import load_scenario, parse_scenario, shipped_scenarios

REQUIRED = {"lrop-08r-circuit", "cruise-1c", "landing-2a", "takeoff-rotation",
            "engine-failure-v1-vr", "go-around", "configuration-change"}

GOOD = """\
name = "test"
description = "a test scenario"
aircraft = "c172p"
runway = "LROP/08R"
nominal_duration_s = 20

[initial]
start = "airborne"
height_ft = 1000
airspeed_kt = 90

[[phase]]
kind = "timed"
duration_s = 5
bank_deg = 20
"""


def _write(tmp_path, text):
    path = tmp_path / "scenario.toml"
    path.write_text(textwrap.dedent(text))
    return path


def test_required_scenarios_are_shipped():
    assert REQUIRED <= set(shipped_scenarios())


@pytest.mark.parametrize("name", shipped_scenarios())
def test_shipped_scenario_loads(name):
    """Every shipped scenario parses, validates and builds fresh phases."""
    scenario = load_scenario(name)
    assert scenario.name == name
    assert scenario.phases
    first, second = scenario.build_phases(), scenario.build_phases()
    assert first[0] is not second[0]


MANOEUVRES = {"manoeuvre-turn-30": ("roll", "y", "yaw"), "manoeuvre-pull-up": ("pitch", "z", "x"),
              "manoeuvre-power-step": ("x", "pitch"), "manoeuvre-heave-step": ("z", "pitch"),
              "manoeuvre-rudder-doublet": ("yaw", "y", "roll")}


def test_the_manoeuvre_library_names_the_channels_each_is_judged_on():
    for name, channels in MANOEUVRES.items():
        assert load_scenario(name).judged_on == channels
    assert load_scenario("lrop-08r-circuit").judged_on == ()


@pytest.mark.parametrize("value", ['["rol"]', '[]', '["x", "x"]', '"x"', '[1]'])
def test_judged_on_names_distinct_channels(tmp_path, value):
    text = (_shipped_text("manoeuvre-turn-30")
            .replace('judged_on = ["roll", "y", "yaw"]', f"judged_on = {value}"))
    with pytest.raises(ConfigError, match="judged_on"):
        parse_scenario(_write(tmp_path, text))


def _shipped_text(name):
    from aircraft.scenario import _shipped_dir

    return (_shipped_dir() / f"{name}.toml").read_text()


def test_circuit_is_flown_on_the_south_side():
    """The circuit's waypoints are right of 08R (south), clear of 08L to the north."""
    circuit = load_scenario("lrop-08r-circuit")
    legs = [p for p in circuit.build_phases() if isinstance(p, LegsPhase)]
    assert legs and all(w.y >= 0 for leg in legs for w in leg.waypoints)
    assert max(w.height for leg in legs for w in leg.waypoints) == pytest.approx(1000 * 0.3048)


def test_good_file_loads(tmp_path):
    scenario = load_scenario(str(_write(tmp_path, GOOD)))
    assert scenario.initial.ground is False
    assert scenario.initial.alt_agl == pytest.approx(304.8)


def test_syntax_error_names_the_line(tmp_path):
    path = _write(tmp_path, GOOD.replace('duration_s = 5', 'duration_s = = 5'))
    with pytest.raises(ConfigError, match=r"scenario.toml:14: invalid TOML: .*\(column \d+\)$"):
        load_scenario(str(path))


def test_unknown_key_names_file_key_and_line(tmp_path):
    path = _write(tmp_path, GOOD.replace("bank_deg = 20", "bank_dgr = 20"))
    with pytest.raises(ConfigError, match=r"scenario.toml:15: phase\[0\]\.bank_dgr: unknown key"):
        load_scenario(str(path))


def test_out_of_range_value(tmp_path):
    path = _write(tmp_path, GOOD.replace("bank_deg = 20", "flaps = 3"))
    with pytest.raises(ConfigError, match=r"phase\[0\]\.flaps: 3 is outside the allowed range \[0, 1\]"):
        load_scenario(str(path))


def test_wrong_type(tmp_path):
    path = _write(tmp_path, GOOD.replace("bank_deg = 20", 'bank_deg = "steep"'))
    with pytest.raises(ConfigError, match="expected a number"):
        load_scenario(str(path))


def test_unknown_phase_kind(tmp_path):
    path = _write(tmp_path, GOOD.replace('kind = "timed"', 'kind = "loop"'))
    with pytest.raises(ConfigError, match="'loop' is not one of: takeoff, legs, approach"):
        load_scenario(str(path))


def test_missing_required_key(tmp_path):
    path = _write(tmp_path, GOOD.replace('airspeed_kt = 90\n', ''))
    with pytest.raises(ConfigError, match=r"initial\.airspeed_kt: missing"):
        load_scenario(str(path))


def test_below_ground_is_rejected(tmp_path):
    """An impossible initial condition (airborne below the runway) is a configuration error."""
    path = _write(tmp_path, GOOD.replace("height_ft = 1000", "height_ft = -200"))
    with pytest.raises(ConfigError, match=r"initial\.height_ft: -200 is outside"):
        load_scenario(str(path))


def test_unknown_aircraft_in_file(tmp_path):
    path = _write(tmp_path, GOOD.replace('"c172p"', '"c999"'))
    with pytest.raises(ConfigError, match="unknown aircraft 'c999'"):
        load_scenario(str(path))


def test_unknown_scenario():
    with pytest.raises(UnknownScenario, match="unknown scenario 'lrop-99x'"):
        load_scenario("lrop-99x")


def test_a_scenario_file_that_is_not_there_is_said_so(tmp_path):
    with pytest.raises(UnknownScenario, match=f"no such scenario file: {tmp_path}/nope.toml"):
        load_scenario(str(tmp_path / "nope.toml"))


def test_with_unknown_aircraft():
    with pytest.raises(UnknownAircraft):
        load_scenario("cruise-1c").with_aircraft("boeing-999")


@pytest.mark.parametrize("waypoints", ["waypoints = []\n", ""])
def test_waypoints_need_points(tmp_path, waypoints):
    """A legs phase with an empty list of waypoints, or none at all, is refused on load (it
    would end at once)."""
    text = GOOD + '\n[[phase]]\nkind = "legs"\n' + waypoints
    with pytest.raises(ConfigError, match="waypoints: needs at least one waypoint"):
        load_scenario(str(_write(tmp_path, text)))


def test_an_engine_the_aircraft_does_not_have_is_refused_on_load(tmp_path):
    """Failing engine 1 of the single-engine C172P is a mistake of the file, said before
    anything flies; so is flying a scenario that fails the 737's second engine with it."""
    text = GOOD + '\n[[phase]]\nkind = "timed"\nduration_s = 5\nfail_engine = 1\n'
    with pytest.raises(ConfigError, match="fail_engine: engine 1 of an aircraft with 1"):
        load_scenario(str(_write(tmp_path, text)))
    assert load_scenario(str(_write(tmp_path, text.replace("fail_engine = 1",
                                                           "fail_engine = 0"))))
    failing = GOOD.replace('"c172p"', '"737"') + (
        '\n[[phase]]\nkind = "timed"\nduration_s = 5\nfail_engine = 1\n')
    with pytest.raises(ConfigError, match="fails engine 1; the c172p has 1"):
        load_scenario(str(_write(tmp_path, failing))).with_aircraft("c172p")


def test_error_line_is_that_of_the_phase_at_fault(tmp_path):
    """With a key repeated in several phases, the error points into the phase at fault."""
    text = GOOD + '\n[[phase]]\nkind = "timed"\nduration_s = 5\nbank_deg = 400\n'
    with pytest.raises(ConfigError, match=r"scenario.toml:20: phase\[1\]\.bank_deg: 400 is outside"):
        load_scenario(str(_write(tmp_path, text)))
