"""robocue cue: CSV or run database in, cue series, metrics and figures out."""

import csv
import json
import math

import pytest

from aircraft.csv_layout import write_csv
from aircraft.flight_model import InitialCondition
from aircraft.mock_model import MockFlightModel, MotionScript
from pipeline.cue_io import COLUMNS
from tests.pipeline.test_cli import assert_one_line_error, robocue

IC = InitialCondition(lat=0.7778, lon=0.4551, terrain_msl=95.7, heading=1.4655,
                      alt_agl=300.0, airspeed=50.0, ground=False)


@pytest.fixture
def flight_csv(tmp_path):
    model = MockFlightModel(MotionScript(lambda t: ((math.sin(0.5 * t), 0.0, -9.80665),
                                                    (0.0, 0.05 * math.sin(t), 0.0))))
    samples = [model.start(IC)] + [model.step(model.trim_controls()) for _ in range(600)]
    path = tmp_path / "flight.csv"
    write_csv(samples, path)
    return path


@pytest.mark.parametrize("algo", ["classical", "optimal"])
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
    assert_one_line_error(robocue("cue", str(flight_csv), "--config", str(config)), 2,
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
