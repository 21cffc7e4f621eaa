"""robocue cue: CSV or run database in, cue series, metrics and figures out."""

import csv
import json
import math

import pytest

from aircraft.mock_model import MockFlightModel, MotionScript
from pipeline.cueing.cue_file import COLUMNS
from tests.pipeline.cli.conftest import IC
from tests.pipeline.cli.runner import assert_one_line_error, robocue


@pytest.mark.parametrize("algo", ["classical", "optimal", "mpc"])
def test_cue_a_csv(tmp_path, flight_csv, algo):
    proc = robocue("cue", str(flight_csv), "--algo", algo, "--json")
    assert proc.returncode == 0, proc.stderr
    metrics = json.loads(proc.stdout)
    assert metrics["algorithm"] == algo and metrics["frames"] == 601
    assert set(metrics["channels"]) == {"x", "y", "z", "roll", "pitch", "yaw"}
    out = tmp_path / f"flight-{algo}-cues.csv"
    with open(out) as handle:
        rows = list(csv.reader(handle))
    assert tuple(rows[0]) == COLUMNS and len(rows) == 602
    assert json.loads(out.with_suffix(".metrics.json").read_text())["frames"] == 601


def test_cue_with_the_known_future(tmp_path, flight_csv):
    proc = robocue("cue", str(flight_csv), "--algo", "mpc", "--known-future", "--json",
                   "--out", str(tmp_path / "future.csv"))
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["frames"] == 601


def test_the_known_future_is_an_option_of_the_mpc_only(flight_csv):
    assert_one_line_error(robocue("cue", str(flight_csv), "--known-future"), 2,
                          "--known-future is an option of --algo mpc, not of --algo optimal")


def test_plots(tmp_path, flight_csv):
    proc = robocue("cue", str(flight_csv), "--plot", str(tmp_path / "figures"))
    assert proc.returncode == 0, proc.stderr
    names = sorted(p.name for p in (tmp_path / "figures").iterdir())
    assert names == ["pitch.png", "roll.png", "x.png", "y.png", "yaw.png", "z.png"]
    assert all((tmp_path / "figures" / n).read_bytes()[:4] == b"\x89PNG" for n in names)


def test_malformed_csv_names_the_line(tmp_path, flight_csv):
    lines = flight_csv.read_text().splitlines()
    fields = lines[5].split(",")
    fields[1] = "oops"
    lines[5] = ",".join(fields)
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(lines) + "\n")
    assert_one_line_error(robocue("cue", str(bad)), 2, "bad.csv:6: fx: not a number: 'oops'")


def test_unknown_input_and_config_errors(tmp_path, flight_csv):
    assert_one_line_error(robocue("cue", str(tmp_path / "none.db")), 2, "no such run database")
    config = tmp_path / "c.toml"
    config.write_text("[tilt]\nrate = 1\n")
    assert_one_line_error(robocue("cue", str(flight_csv), "--cueing", str(config)), 2,
                          "tilt.rate: unknown key")


def test_too_short_input(tmp_path, flight_csv):
    short = tmp_path / "short.csv"
    short.write_text("\n".join(flight_csv.read_text().splitlines()[:2]) + "\n")
    assert_one_line_error(robocue("cue", str(short)), 2, "at least 2 are needed")


def test_cue_a_run_database(tmp_path):
    """A recording made by robocue fly is cued straight from its database."""
    from aircraft.recording import RunRecorder

    model = MockFlightModel(MotionScript.sine(0, 1.0, 0.2))
    path = tmp_path / "run.db"
    with RunRecorder(path) as recorder:
        recorder.begin("mock", "mock", 60, 120, False)
        recorder.append(model.start(IC))
        for _ in range(300):
            recorder.append(model.step(model.trim_controls()))
        recorder.finish("completed")
    proc = robocue("cue", str(path), "--algo", "classical", "--out", str(tmp_path / "c.csv"))
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("mock (run 1): classical washout, 301 frames")
    assert (tmp_path / "c.metrics.json").is_file()


def test_nan_and_absurd_rows_are_guarded_not_fatal(tmp_path, flight_csv):
    """NaN, infinite and absurd rows in a CSV input: the run completes with finite output,
    the frames are held and the event is in the metrics."""
    lines = flight_csv.read_text().splitlines()
    for k in range(100, 130):
        fields = lines[k].split(",")
        fields[1] = "nan" if k < 110 else ("inf" if k < 120 else "1e9")
        lines[k] = ",".join(fields)
    bad = tmp_path / "rows.csv"
    bad.write_text("\n".join(lines) + "\n")
    proc = robocue("cue", str(bad), "--json", "--out", str(tmp_path / "rows-cues.csv"))
    assert proc.returncode == 0, proc.stderr
    metrics = json.loads(proc.stdout)
    assert metrics["held_frames"] >= 30
    assert metrics["events"][0]["kind"] == "input-rejected"
    with open(tmp_path / "rows-cues.csv") as handle:
        rows = list(csv.reader(handle))[1:]
    assert all(math.isfinite(float(v)) for row in rows for v in row)


def test_no_output_over_an_input_or_outside_a_regular_file(tmp_path, flight_csv):
    """--out over the input, into a device, --plot onto a file or where nothing can be
    written: one line, exit 2, nothing written."""
    before = flight_csv.read_bytes()
    (tmp_path / "figures").write_text("a file")
    for args, message in (
        (["--out", str(flight_csv)], "also an input of this command"),
        (["--out", "/dev/null"], "not a regular file"),
        (["--plot", str(tmp_path / "figures")], "not a directory"),
        (["--plot", "/proc/robocue/figures"], "cannot write in /proc"),
    ):
        assert_one_line_error(robocue("cue", str(flight_csv), *args), 2, message)
    assert flight_csv.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["figures", "flight.csv"]


def test_a_ga_filter_too_extreme_to_run_is_refused(tmp_path, flight_csv):
    """Finite coefficients that overflow once discretised: one line, no NaN cues written."""
    from pipeline.cueing.config import load_config
    from pipeline.cueing.washouts.filter_set import FilterSet
    from pipeline.cueing.washouts.optimal import OptimalWashout

    text = FilterSet.from_optimal(OptimalWashout(load_config().optimal)).to_toml()
    start = text.index('channel = "heave"')
    heave = text[start:].split("num = [", 1)
    extreme = tmp_path / "extreme.toml"
    extreme.write_text(text[:start] + heave[0] + "num = [-1.6e307, " + heave[1].split(", ", 1)[1])
    proc = robocue("cue", str(flight_csv), "--algo", "ga", "--filter", str(extreme))
    assert_one_line_error(proc, 2, "not finite once discretised")
    assert not (tmp_path / "flight-ga-cues.csv").exists()


def test_units_that_look_wrong_give_one_warning_each_and_the_cues(tmp_path, flight_csv):
    """t in ms, forces in g: cued anyway, each column's doubt on one stderr line."""
    lines = flight_csv.read_text().splitlines()
    header = lines[0].split(",")
    t, forces = header.index("t"), [header.index(c) for c in ("fx", "fy", "fz")]
    rows = []
    for line in lines[1:]:
        fields = line.split(",")
        fields[t] = repr(float(fields[t]) * 1000)
        for k in forces:
            fields[k] = repr(float(fields[k]) / 9.80665)
        rows.append(",".join(fields))
    odd = tmp_path / "odd.csv"
    odd.write_text("\n".join([lines[0], *rows]) + "\n")
    proc = robocue("cue", str(odd), "--algo", "classical")
    assert proc.returncode == 0, proc.stderr
    warnings = proc.stderr.strip().splitlines()
    assert len(warnings) == 2 and all(w.startswith("robocue: warning: ") for w in warnings)
    assert "t: median frame step" in warnings[0] and "are the forces in g?" in warnings[1]
