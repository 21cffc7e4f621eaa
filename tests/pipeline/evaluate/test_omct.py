"""The OMCT on the cue and on what the robot delivers: for a motion well inside the robot's
envelope the two agree; the JSON carries the class at 1 rad/s with its boundaries."""

import json

import pytest

from pipeline.cli.main import main
from pipeline.cueing import omct
from pipeline.cueing.config import load_config
from pipeline.cueing.washouts.registry import make_stage
from pipeline.evaluate.omct import run_omct
from robot.cell import load_cell
from robot.model.kinematics import RobotModel


def test_the_robot_delivers_the_surge_cue_it_is_given_at_1_rad_s():
    config = load_config()
    result = run_omct("optimal", lambda: make_stage("optimal", config),
                      RobotModel(load_cell()), ("surge",), (1.0,))
    point = result.at("surge")
    assert point.delivered.gain == pytest.approx(point.cue.gain, rel=0.05)
    assert point.delivered.phase_deg == pytest.approx(point.cue.phase_deg, abs=3.0)
    plain = result.to_json()
    assert plain["boundaries"] == omct.BOUNDARIES
    assert plain["tests"]["surge"]["fidelity_at_1_rad_s"] == {
        "cue": point.cue.fidelity, "delivered": point.delivered.fidelity}


def test_the_command_writes_its_json_and_one_bode_figure_per_test(tmp_path, capsys):
    out = tmp_path / "omct"
    assert main(["omct", "--tests", "roll,surge", "--frequencies", "1", "--no-delivered",
                 "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == [
        "omct-optimal-roll.png", "omct-optimal-surge.png", "omct-optimal.json"]
    written = json.loads((out / "omct-optimal.json").read_text())
    assert written["figures"] == [str(out / "omct-optimal-roll.png"),
                                  str(out / "omct-optimal-surge.png")]
    assert "fidelity at 1 rad/s" in capsys.readouterr().out


def test_the_command_prints_json_and_refuses_an_unknown_test_on_one_line(capsys):
    assert main(["omct", "--tests", "yaw,sway-roll", "--frequencies", "1,2.512",
                 "--no-delivered", "--json"]) == 0
    plain = json.loads(capsys.readouterr().out)
    assert list(plain["tests"]) == ["yaw", "sway-roll"]
    assert [p["omega"] for p in plain["tests"]["yaw"]["points"]] == [1.0, 2.512]
    assert plain["tests"]["yaw"]["points"][0]["delivered"] is None
    assert "fidelity_at_1_rad_s" not in plain["tests"]["sway-roll"]  # a cross-coupling
    assert main(["omct", "--tests", "surge-pitch", "--frequencies", "1,6.31", "--no-delivered",
                 "--json"]) == 0
    points = json.loads(capsys.readouterr().out)["tests"]["surge-pitch"]["points"]
    # At 6.31 rad/s the coordination's tilt runs at its acceleration limit: flagged.
    assert [p["tilt_limited"] for p in points] == [False, True]
    with pytest.raises(SystemExit) as info:
        main(["omct", "--tests", "rol"])
    assert info.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown test 'rol'" in err[0]
