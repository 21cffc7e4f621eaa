"""tools/mutation.py: the safety modules it names exist, and it tells strong tests from weak."""

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _tool():
    spec = importlib.util.spec_from_file_location("mutation_tool", ROOT / "tools" / "mutation.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look themselves up there
    spec.loader.exec_module(module)
    return module


def test_every_safety_module_and_its_tests_exist():
    tool = _tool()
    names = [m.name for m in tool.MODULES]
    assert len(names) == len(set(names))
    for module in tool.MODULES:
        assert (ROOT / module.source).is_file(), module.source
        assert module.tests and all((ROOT / t).is_file() for t in module.tests), module.tests


def _run(tmp_path, *args):
    out = tmp_path / "result.json"
    done = subprocess.run([sys.executable, str(ROOT / "tools" / "mutation.py"), "guard",
                           "--quiet", "--json", str(out), *args],
                          capture_output=True, text=True, cwd=tmp_path, timeout=600)
    return done, json.loads(out.read_text()) if out.exists() else None


def test_the_input_guard_kills_every_mutant_and_weak_tests_do_not(tmp_path):
    """The input guard's own tests kill all its mutants (exit 0); one test that only passes
    a normal sample kills few, and the tool says so (exit 1, survivors with their diffs)."""
    done, result = _run(tmp_path)
    assert done.returncode == 0, done.stdout + done.stderr
    (guard,) = result
    assert guard["total"] > 30 and guard["killed"] == guard["total"] and not guard["survivors"]
    weak, result = _run(tmp_path, "--tests",
                        "tests/aircraft/test_guard.py::test_normal_sample_passes")
    assert weak.returncode == 1 and "below 90%" in weak.stdout
    (guard,) = result
    assert guard["score"] < 0.9 and guard["survivors"]
    assert all("--- aircraft/guard.py" in diff for diff in guard["survivors"].values())
