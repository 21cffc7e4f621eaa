"""The layout's import rules, read from the source (every import, at the top of a module or
inside a function): the data flow aircraft -> cueing -> robot motion -> robot link shows in
what may import what, and no module reaches back."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("aircraft", "pipeline", "robot")
MAX_LINES = 400


def _modules() -> dict[str, Path]:
    modules = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            if path.name.endswith("_pb2.py"):
                continue  # generated protobuf code
            parts = path.relative_to(ROOT).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            modules[name] = path
    return modules


MODULES = _modules()


def _resolve(name: str) -> str | None:
    """The project module an imported name belongs to (a module, or a name in a package)."""
    while name:
        if name in MODULES:
            return name
        name = name.rpartition(".")[0]
    return None


def _imports(module: str) -> set[str]:
    tree = ast.parse(MODULES[module].read_text(), str(MODULES[module]))
    package = module if MODULES[module].name == "__init__.py" else module.rpartition(".")[0]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, *([base] if base else [])])
            names = [f"{base}.{alias.name}" for alias in node.names] + [base]
        else:
            continue
        for name in names:
            target = _resolve(name)
            if target is not None and target != module and not module.startswith(target + "."):
                found.add(target)
    return found


GRAPH = {module: _imports(module) for module in MODULES}


def _within(module: str, *prefixes: str) -> bool:
    return any(module == p or module.startswith(p + ".") for p in prefixes)


JOINING = ("pipeline.mpc", "pipeline.chain", "pipeline.run", "pipeline.live", "pipeline.evaluate")
"""The packages that join cueing to the robot, from the floor up."""

RULES = [
    # (who, may not import, why)
    ("aircraft", ("pipeline", "robot"), "the flight models know nothing of cueing or the robot"),
    ("robot", ("pipeline",), "the robot side is driven by the pipeline, never the other way"),
    ("pipeline.cueing", ("robot", "pipeline.tuning", *JOINING, "pipeline.cli"),
     "cueing turns aircraft samples into head cues and nothing else"),
    ("pipeline.tuning", ("robot", *JOINING, "pipeline.cli"), "tuning works on cueing alone"),
    ("pipeline.mpc", ("robot.link", *JOINING[1:], "pipeline.cli", "pipeline.view"),
     "the MPC plans on the robot's model; it is one cueing stage of the chain"),
    ("pipeline.chain", (*JOINING[2:], "pipeline.cli", "pipeline.view"),
     "the chain is what the run, the live flight and the evaluation are made of"),
    ("pipeline.run", ("pipeline.live", "pipeline.evaluate", "pipeline.cli", "pipeline.view"),
     "the run is one use of the chain beside the others"),
    ("pipeline.live", ("pipeline.run", "pipeline.evaluate", "pipeline.cli", "pipeline.view"),
     "the live flight is one use of the chain beside the others"),
    ("pipeline.evaluate", ("robot.link", "pipeline.live", "pipeline.cli", "pipeline.view"),
     "the evaluation runs the chain in one process, measured as the run is"),
    ("pipeline.view", (*JOINING, "pipeline.cli", "pipeline.tuning", "robot.motion",
                       "robot.link"), "the view draws what it is given"),
    ("robot.model", ("robot.motion", "robot.link"), "the cell's model is shared by both"),
    ("robot.motion", ("robot.link",), "robot motion makes setpoints; it does not send them"),
    ("robot.link", ("robot.motion",), "the link carries setpoints; it does not make them"),
]


@pytest.mark.parametrize("who, banned, why", RULES, ids=[r[0] for r in RULES])
def test_import_rules(who, banned, why):
    broken = sorted(f"{module} imports {target}" for module, targets in GRAPH.items()
                    if _within(module, who) for target in targets if _within(target, *banned))
    assert not broken, f"{why}:\n" + "\n".join(broken)


def test_no_import_circles():
    """Tarjan's strongly connected components over every import: none larger than one."""
    index, low, stack, on_stack, circles = {}, {}, [], set(), []

    def visit(node):
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for target in GRAPH[node]:
            if target not in index:
                visit(target)
                low[node] = min(low[node], low[target])
            elif target in on_stack:
                low[node] = min(low[node], index[target])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == node:
                    break
            # A package's __init__ importing its own modules is not a circle.
            if len(component) > 1:
                circles.append(sorted(component))

    for module in GRAPH:
        if module not in index:
            visit(module)
    assert not circles, "\n".join(" <-> ".join(c) for c in circles)


def test_no_module_is_over_400_lines():
    long = sorted(f"{name}: {n}" for name, path in MODULES.items()
                  if (n := len(path.read_text().splitlines())) > MAX_LINES)
    assert not long, "\n".join(long)


def test_the_checks_see_the_imports(tmp_path):
    """The reader finds an import inside a function and a relative one: a rule cannot pass
    because the imports went unread."""
    assert "pipeline.cueing.stage" in GRAPH["pipeline.chain.motion_chain"]
    assert all(_within(t, "aircraft", "pipeline.cueing", "pipeline.errors")
               for t in GRAPH["pipeline.cueing.stage"])
    assert len(MODULES) > 100


def test_the_tests_mirror_the_packages():
    """Every folder of tests is the test folder of a package folder (or of tools/), and
    every package folder with modules of its own has one: tests/robot/link/mock tests
    robot/link/mock."""
    tests = ROOT / "tests"
    test_dirs = {p.parent.relative_to(tests) for p in tests.rglob("test_*.py")} - {Path(".")}
    package_dirs = {p.parent.relative_to(ROOT) for package in PACKAGES
                    for p in (ROOT / package).rglob("*.py")
                    if p.name != "__init__.py" and not p.name.endswith("_pb2.py")
                    and p.name != "__main__.py"} | {Path("tools")}
    assert sorted(map(str, test_dirs - package_dirs)) == []
    assert sorted(map(str, package_dirs - test_dirs)) == []


def test_the_robot_and_aircraft_sides_name_nothing_above_them():
    """Not even in a string: no module under robot/ or aircraft/ names a module of the
    pipeline package (the launcher starts the link's processes as ``python -m robot.link``),
    so either side can be used, and read, without it."""
    import re

    root = Path(__file__).resolve().parents[1]
    module = re.compile(r"\bpipeline\.\w|[\"']pipeline[\"'.]")
    named = [f"{path.relative_to(root)}:{number}"
             for package in ("robot", "aircraft") for path in sorted((root / package).rglob("*.py"))
             for number, line in enumerate(path.read_text().splitlines(), start=1)
             if module.search(line)]
    assert named == []
