"""The optional parts: a command whose extra is missing says which on one line and exits 2
before it starts anything, and the main job runs with none of them installed."""

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from tests.pipeline.run.test_scenario_run import SHORT_FINAL

ROOT = Path(__file__).resolve().parents[3]
OPTIONAL = ("daqp", "osqp", "proxsuite", "clarabel", "pygame", "distributed", "dask", "viser",
            "mkdocs")


def _robocue_without(modules, args, timeout=120) -> subprocess.CompletedProcess:
    """``robocue ARGS`` in a fresh interpreter where ``modules`` cannot be imported (as if
    their extras were not installed)."""
    code = textwrap.dedent(f"""
        import sys
        for name in {list(modules)!r}:
            sys.modules[name] = None
        from pipeline.cli.main import main
        sys.exit(main({list(args)!r}))
    """)
    return subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                          text=True, timeout=timeout)


@pytest.mark.parametrize("args, extra", [
    (["view", "nowhere.db"], "view"),
    (["cue", "nowhere.csv", "--algo", "mpc"], "mpc"),
    (["evaluate", "--scenarios", "landing-2a"], "evaluate"),
    (["evaluate", "--sequential", "--scenarios", "landing-2a", "--algos", "mpc+future"], "mpc"),
    (["run", "takeoff-rotation", "--compare"], "mpc"),
    (["live", "--controls", "keyboard"], "live"),
])
def test_a_missing_extra_is_named_on_one_line_exit_2(args, extra):
    result = _robocue_without(OPTIONAL, args)
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2, result.stderr
    assert len(lines) == 1 and f"the '{extra}' extra" in lines[0]
    assert f"pip install 'robocue[{extra}]'" in lines[0]


def test_sequential_work_needs_no_cluster():
    """--sequential: no Dask, so no extra asked for (the missing recording is the error)."""
    result = _robocue_without(OPTIONAL, ["evaluate", "--sequential", "--scenarios", "none",
                                         "--recordings", "nowhere.db"])
    assert "extra" not in result.stderr and result.returncode == 2, result.stderr


@pytest.mark.jsbsim
@pytest.mark.hil
def test_the_main_job_runs_without_any_extra(tmp_path):
    scenario = tmp_path / "short-final.toml"
    scenario.write_text(SHORT_FINAL)
    result = _robocue_without(OPTIONAL, ["run", str(scenario), "--out", str(tmp_path / "r.db")],
                              timeout=300)
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-2000:]
    assert (tmp_path / "r.html").exists()
