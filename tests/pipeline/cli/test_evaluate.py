"""robocue evaluate: the matrix's table on the terminal, as JSON and as HTML; bad input a
one-line error."""

import json

import pytest

from tests.pipeline.cli.runner import assert_one_line_error, robocue, robocue_process


def test_evaluate_writes_the_table(tmp_path, flight_csv):
    out, page = tmp_path / "table.json", tmp_path / "table.html"
    proc = robocue("evaluate", "--scenarios", "none", "--recordings", str(flight_csv),
                   "--algos", "classical,optimal", "--sequential", "--json", str(out),
                   "--html", str(page))
    assert proc.returncode == 0, proc.stderr
    lines = [line for line in proc.stdout.splitlines() if line.startswith(str(flight_csv))]
    assert len(lines) == 2 and "optimal" in lines[1] and "(x1.00)" in lines[1]
    rows = json.loads(out.read_text())
    assert [r["algorithm"] for r in rows] == ["classical", "optimal"]
    assert rows[1]["ratio_to_optimal"] == 1.0 and rows[0]["total_sensed_error"] > 0
    html = page.read_text()
    assert html.count("<tr class=\"ok\">") == 2 and "total sensed error" in html


def test_evaluate_on_the_default_local_cluster(tmp_path, flight_csv):
    """Without --sequential: a local Dask cluster, the same numbers."""
    out, plain = tmp_path / "cluster.json", tmp_path / "plain.json"
    common = ("evaluate", "--scenarios", "none", "--recordings", str(flight_csv), "--algos",
              "classical,optimal")
    # A fresh interpreter: Dask's logging keeps the stream it first found.
    assert robocue_process(*common, "--workers", "2", "--json", str(out)).returncode == 0
    assert robocue(*common, "--sequential", "--json", str(plain)).returncode == 0
    strip = [{k: v for k, v in r.items() if k not in ("frame_ms", "mpc")}
             for r in json.loads(out.read_text())]
    assert strip == [{k: v for k, v in r.items() if k not in ("frame_ms", "mpc")}
                     for r in json.loads(plain.read_text())]


@pytest.mark.parametrize("args, message", [
    (["--algos", "fancy"], "unknown algorithm 'fancy'"),
    (["--algos", "ga"], "--algos ga needs --filter FILTER.toml"),
    (["--scenarios", "no-such-scenario"], "no-such-scenario"),
    (["--scenarios", "none"], "nothing to evaluate"),
])
def test_bad_input_is_a_one_line_error(args, message):
    assert_one_line_error(robocue("evaluate", "--sequential", *args), 2, message)


def test_a_malformed_scheduler_address_is_a_usage_error():
    proc = robocue("evaluate", "--scheduler", "nonsense")
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "not a scheduler address" in lines[0]
