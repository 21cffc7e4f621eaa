"""robocue robot fk / ik for people and scripts."""

import json

from tests.pipeline.cli.runner import assert_one_line_error, robocue


def test_fk_at_zero():
    proc = robocue("robot", "fk", "0", "0", "0", "0", "0", "0")
    assert proc.returncode == 0 and proc.stderr == ""
    out = json.loads(proc.stdout)
    assert [round(v, 6) for v in out["position_mm"]] == [1716.0, 0.0, 2020.0]
    assert abs(out["euler_zyx_deg"]["pitch"] - 90.0) < 1e-9


def test_ik_round_trip_through_fk():
    fk = json.loads(robocue("robot", "fk", "5", "12", "-8", "3", "40", "-2", "--frame", "flange",
                            "--track", "620").stdout)
    x, y, z = fk["position_mm"]
    e = fk["euler_zyx_deg"]
    proc = robocue("robot", "ik", str(x), str(y), str(z), str(e["roll"]), str(e["pitch"]),
                   str(e["yaw"]), "--frame", "flange", "--track", "620")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["residual_mm"] < 0.01 and abs(out["track_mm"] - 620) < 1e-9


def test_unreachable_pose_is_a_one_line_error():
    assert_one_line_error(robocue("robot", "ik", "9000", "0", "2500", "0", "0", "0"), 1,
                          "pose not reachable: closest is")


def test_malformed_cell(tmp_path):
    path = tmp_path / "cell.toml"
    path.write_text("[robot]\nmodel = 3\n")
    assert_one_line_error(robocue("robot", "fk", "0", "0", "0", "0", "0", "0", "--cell", str(path)),
                          2, "robot.model: expected a string")


def test_non_finite_numbers_are_refused_in_every_numeric_argument():
    for argv, message in (
        (["robot", "fk", "nan", "0", "0", "0", "0", "0"], "not a finite number: 'nan'"),
        (["robot", "fk", "0", "0", "0", "0", "0", "0", "--track", "nan"], "--track"),
        (["robot", "ik", "0", "0", "inf", "0", "0", "0"], "not a finite number: 'inf'"),
        (["robot", "ik", "0", "0", "0", "0", "0", "0", "--track", "-inf"], "--track"),
        (["workspace", "--step", "0"], "must be in (0, 90] deg"),
        (["workspace", "--step", "-5"], "must be in (0, 90] deg"),
        (["workspace", "--step", "nan"], "not a finite number"),
        (["workspace", "--step", "inf"], "not a finite number"),
        (["workspace", "--window", "nan"], "not a finite number"),
    ):
        proc = robocue(*argv)
        assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
        assert len(proc.stderr.strip().splitlines()) == 1 and message in proc.stderr


def test_a_target_out_of_any_reach_is_unreachable_not_a_crash():
    assert_one_line_error(robocue("robot", "ik", "1e308", "0", "0", "0", "0", "0"), 1,
                          "pose not reachable")


def test_publish_joints_refuses_a_non_finite_amplitude(tmp_path):
    from tests.robot.link.bridge_support import loopback_link

    path = loopback_link(tmp_path, "amp")
    for value in ("nan", "inf", "-inf"):
        proc = robocue("publish-joints", "--link", str(path), "--seconds", "0.1",
                       f"--amplitude={value}")
        assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
        assert len(proc.stderr.strip().splitlines()) == 1
        assert f"--amplitude: not a finite number: '{value}'" in proc.stderr
