"""Mutation testing of the safety modules with mutmut, one module at a time.

Each module is mutated in a scratch copy of the project (the checkout is never touched) and
each of its mutants is run against that module's own tests only, so a module takes minutes on
two cores. Prints killed / total per module, the score, and every surviving mutant's diff;
writes the same as JSON with ``--json``. Exit status 1 when a module scores below ``--floor``.

    .venv/bin/python tools/mutation.py                      # every safety module
    .venv/bin/python tools/mutation.py limit_guard tilt     # some of them
    .venv/bin/python tools/mutation.py --list               # the modules and their tests

Mutations of message text are not generated: the statements that raise an exception, warn,
log or record a player event (``raise ...(...)``, ``warnings.warn``, ``log.*``,
``self._event(...)``). A changed word in a message is not a change of behaviour; messages a
caller acts on (the guards' reasons, the servo's faults) are returned values and are
mutated. Everything else mutmut generates is run.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class SafetyModule:
    """One module under mutation and the tests that speak for it."""

    name: str
    source: str
    tests: tuple[str, ...]


PLAYER_TESTS = ("tests/robot/link/test_reference_player.py",
                "tests/robot/link/test_reference_player_streams.py")
BRIDGE_TESTS = ("tests/robot/link/test_bridge.py", "tests/robot/link/test_bridge_sessions.py",
                "tests/robot/link/test_bridge_status.py", "tests/robot/link/test_bridge_channels.py")

MODULES = (
    SafetyModule(
        "guard",
        "aircraft/guard.py",
        ("tests/aircraft/test_guard.py", "tests/aircraft/test_flight.py"),
    ),
    SafetyModule("tilt", "pipeline/cueing/tilt.py", ("tests/pipeline/cueing/test_tilt.py",)),
    SafetyModule(
        "cueing_config",
        "pipeline/cueing/config.py",
        ("tests/pipeline/cueing/test_config.py",),
    ),
    SafetyModule(
        "vestibular",
        "pipeline/cueing/vestibular.py",
        ("tests/pipeline/cueing/test_vestibular.py", "tests/pipeline/cueing/test_config.py"),
    ),
    SafetyModule("ik", "robot/motion/ik.py", ("tests/robot/motion/test_ik.py",)),
    SafetyModule("collision", "robot/model/collision.py", ("tests/robot/model/test_collision.py",)),
    SafetyModule(
        "clearance_anchor",
        "robot/model/clearance_anchor.py",
        ("tests/robot/model/test_clearance_anchor.py",),
    ),
    SafetyModule(
        "clearance_guard",
        "robot/model/clearance_guard.py",
        ("tests/robot/model/test_clearance_guard.py",),
    ),
    SafetyModule("motion_stage", "robot/motion/stage.py", ("tests/robot/motion/test_stage.py",)),
    SafetyModule("trajectory", "robot/motion/trajectory.py", ("tests/robot/motion/test_trajectory.py",)),
    SafetyModule("speed_window", "robot/speed_window.py", ("tests/robot/motion/test_trajectory.py",)),
    SafetyModule("limit_guard", "robot/model/limit_guard.py", ("tests/robot/model/test_limit_guard.py",)),
    SafetyModule("reference_player", "robot/link/reference_player.py", PLAYER_TESTS),
    SafetyModule("playback", "robot/link/playback.py", PLAYER_TESTS),
    SafetyModule("command_numbers", "robot/link/command_numbers.py", PLAYER_TESTS),
    SafetyModule("bridge", "robot/link/bridge.py", BRIDGE_TESTS),
    SafetyModule("egm_session", "robot/link/egm_session.py", BRIDGE_TESTS),
    SafetyModule(
        "servo_model",
        "robot/link/mock/servo_model.py",
        ("tests/robot/link/mock/test_servo_model.py", "tests/robot/link/mock/test_controller.py"),
    ),
)

# Lines whose strings are only words for a person: not mutated.
MESSAGE_PATTERNS = (
    r"^\s*raise \w+\(",
    r"^\s*warnings\.warn\(",
    r"^\s*log(ger)?\.\w+\(",
    r"^\s*self\._event\(",
)

# A mutant that fails a test, runs past its time, or crashes the test process is told apart.
DETECTED = ("killed", "timeout", "segfault")

COPIED = ("aircraft", "pipeline", "robot", "tests", "pyproject.toml", "README.md")


def _mutmut_section(module: SafetyModule) -> str:
    lines = [
        "",
        "[tool.mutmut]",
        'source_paths = ["aircraft", "pipeline", "robot"]',
        f'only_mutate = ["{module.source}"]',
        f"pytest_add_cli_args_test_selection = {json.dumps(list(module.tests))}",
        'pytest_add_cli_args = ["-q", "-p", "no:cacheprovider", "-p", "no:randomly"]',
        f"do_not_mutate_patterns = {json.dumps(list(MESSAGE_PATTERNS))}",
        "use_git_change_detection = false",
        "track_dependencies = false",
        'process_isolation = "forkserver"',
        "timeout_multiplier = 5.0",
        "timeout_constant = 10.0",
        "",
    ]
    return "\n".join(lines)


def _scratch_copy(module: SafetyModule, where: Path) -> None:
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.db", "*.db-wal", "*.db-shm")
    for name in COPIED:
        source = ROOT / name
        if source.is_dir():
            shutil.copytree(source, where / name, ignore=ignore)
        else:
            shutil.copy2(source, where / name)
    with open(where / "pyproject.toml", "a", encoding="utf-8") as file:
        file.write(_mutmut_section(module))


@dataclass(frozen=True)
class ModuleResult:
    """Counts by mutmut status, and the surviving mutants with their diffs."""

    name: str
    source: str
    counts: dict[str, int]
    survivors: dict[str, str]
    seconds: float

    @property
    def total(self) -> int:
        return sum(self.counts.values())

    @property
    def killed(self) -> int:
        """Mutants the tests told apart: failed, timed out or crashed the test process."""
        return sum(self.counts.get(status, 0) for status in DETECTED)

    @property
    def score(self) -> float:
        return self.killed / self.total if self.total else 0.0


_READ_RESULTS = """
import json
from mutmut.mutation.data import SourceFileMutationData
from mutmut.mutation.diff_apply import get_diff_for_mutant
from mutmut.stats import status_by_exit_code
from mutmut.utils.file_utils import walk_mutatable_files
out = {}
for path in walk_mutatable_files():
    data = SourceFileMutationData(path=path)
    data.load()
    for name, code in data.exit_code_by_key.items():
        status = status_by_exit_code[code]
        diff = "" if status in ("killed", "timeout", "segfault") else get_diff_for_mutant(name, path=path)
        out[name] = (status, diff)
print(json.dumps(out))
"""


def run_module(module: SafetyModule, max_children: int, keep: Path | None) -> ModuleResult:
    """Mutate one module in a scratch copy and collect what mutmut found."""
    scratch = Path(tempfile.mkdtemp(prefix=f"robocue-mutation-{module.name}-"))
    started = time.monotonic()
    try:
        _scratch_copy(module, scratch)
        env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1"}
        python = sys.executable
        run = subprocess.run(
            [python, "-m", "mutmut", "run", "--max-children", str(max_children)],
            cwd=scratch,
            env=env,
            capture_output=True,
            text=True,
        )
        if run.returncode != 0:
            tail = (run.stdout + run.stderr).strip().splitlines()[-15:]
            raise RuntimeError(f"mutmut run failed for {module.name}:\n" + "\n".join(tail))
        # The statuses and the surviving mutants' diffs, read in one process.
        listed = subprocess.run(
            [python, "-c", _READ_RESULTS], cwd=scratch, env=env, capture_output=True, text=True,
        )
        if listed.returncode != 0:
            raise RuntimeError(f"reading mutmut's results failed for {module.name}:\n"
                               + listed.stderr.strip()[-2000:])
        counts: dict[str, int] = {}
        survivors: dict[str, str] = {}
        for name, (status, diff) in json.loads(listed.stdout).items():
            counts[status] = counts.get(status, 0) + 1
            if status not in DETECTED:
                survivors[name] = f"{status}\n{diff.strip()}"
        return ModuleResult(module.name, module.source, counts, survivors, time.monotonic() - started)
    finally:
        if keep is not None:
            target = keep / module.name
            shutil.rmtree(target, ignore_errors=True)
            shutil.copytree(scratch, target, symlinks=True)
        shutil.rmtree(scratch, ignore_errors=True)


def _write_json(path: Path, results: list[ModuleResult]) -> None:
    """The results so far (written after each module, so a long run can be read as it goes)."""
    payload = [
        {
            "module": r.name,
            "source": r.source,
            "counts": r.counts,
            "killed": r.killed,
            "total": r.total,
            "score": r.score,
            "seconds": round(r.seconds, 1),
            "survivors": r.survivors,
        }
        for r in results
    ]
    path.write_text(json.dumps(payload, indent=2, ensure_ascii=False) + "\n", encoding="utf-8")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("modules", nargs="*", help="module names (default: all); see --list")
    parser.add_argument("--list", action="store_true", help="print the modules and their tests")
    parser.add_argument("--max-children", type=int, default=2, help="mutants run at once (default 2)")
    parser.add_argument("--floor", type=float, default=0.90, help="lowest acceptable score (default 0.90)")
    parser.add_argument("--json", type=Path, help="write the results here as JSON")
    parser.add_argument("--keep", type=Path, help="keep each module's scratch copy under this directory")
    parser.add_argument("--quiet", action="store_true", help="do not print the surviving mutants' diffs")
    parser.add_argument("--tests", nargs="+", metavar="PATH",
                        help="run these tests against the mutants instead of the module's own (one module)")
    args = parser.parse_args(argv)

    by_name = {module.name: module for module in MODULES}
    if args.list:
        for module in MODULES:
            print(f"{module.name:18} {module.source:30} {' '.join(module.tests)}")
        return 0
    unknown = [name for name in args.modules if name not in by_name]
    if unknown:
        print(f"mutation: unknown module {unknown[0]!r}; known: {', '.join(by_name)}", file=sys.stderr)
        return 2
    chosen = [by_name[name] for name in args.modules] if args.modules else list(MODULES)
    if args.tests:
        if len(chosen) != 1:
            print("mutation: --tests needs exactly one module", file=sys.stderr)
            return 2
        missing = [path for path in args.tests if not (ROOT / path.split("::")[0]).exists()]
        if missing:
            print(f"mutation: no such test file: {missing[0]}", file=sys.stderr)
            return 2
        chosen = [SafetyModule(chosen[0].name, chosen[0].source, tuple(args.tests))]

    results = []
    for module in chosen:
        try:
            result = run_module(module, args.max_children, args.keep)
        except RuntimeError as error:
            print(f"mutation: {error}", file=sys.stderr)
            return 1
        results.append(result)
        others = {k: v for k, v in result.counts.items() if k != "killed"}
        print(
            f"{result.name:18} {result.killed:4d} / {result.total:4d} killed  {result.score:6.1%}"
            f"  {result.seconds:6.0f} s  {others if others else ''}",
            flush=True,
        )
        if not args.quiet:
            for name, diff in result.survivors.items():
                print(f"  -- {name}: {diff}")
        if args.json:
            _write_json(args.json, results)

    print()
    print(f"{'module':18} {'killed':>6} {'total':>6} {'score':>7}")
    for result in results:
        print(f"{result.name:18} {result.killed:6d} {result.total:6d} {result.score:7.1%}")
    low = [r.name for r in results if r.score < args.floor]
    if low:
        print(f"below {args.floor:.0%}: {', '.join(low)}")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
