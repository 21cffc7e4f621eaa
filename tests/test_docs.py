"""The documentation site builds with ``mkdocs build --strict`` (a broken link or a page left
out of the navigation fails it), and its search finds what the former README told."""

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _build(directory: Path, config: Path = ROOT / "mkdocs.yml") -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict",
                           "-f", str(config), "-d", str(directory)], cwd=ROOT,
                          capture_output=True, text=True, timeout=600,
                          env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})


def test_the_documentation_builds_strict_and_its_search_finds_the_terms(tmp_path):
    result = _build(tmp_path / "site")
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-4000:]
    index = json.loads((tmp_path / "site" / "search" / "search_index.json").read_text())
    text = " ".join(doc["text"] + " " + doc["title"] for doc in index["docs"]).lower()
    for term in ("OMCT", "EGM", "lockstep", "known future", "link-setup", "access control"):
        assert term.lower() in text, term


def test_a_broken_link_fails_the_build(tmp_path):
    docs = tmp_path / "docs"
    docs.mkdir()
    (docs / "index.md").write_text("# Home\n\nSee [nowhere](no-such-page.md).\n")
    config = tmp_path / "mkdocs.yml"
    config.write_text(f"site_name: t\ndocs_dir: {docs}\nnav:\n  - Home: index.md\n")
    assert _build(tmp_path / "site", config).returncode != 0


def _named(page: Path) -> set[str]:
    """The words of every `code span` of a page: `key`, `[table.key]`, `a.b[].c` each name
    their parts."""
    import re

    spans = re.findall(r"`([^`\n]+)`", page.read_text(encoding="utf-8"))
    return {word for span in spans for word in re.split(r"[^A-Za-z0-9_-]+", span) if word}


def test_the_reference_names_every_key_table_column_field_and_status_the_code_has(tmp_path):
    import dataclasses
    import sqlite3
    import tomllib

    from aircraft.recording import RunRecorder
    from aircraft.scenario import PHASE_KINDS
    from pipeline.chain.recording import MotionRecorder
    from pipeline.cli import exits
    from robot.link.security import ROLES
    from robot.link.zenoh_session import Keys
    from robot.proto import link_pb2

    def keys(value):
        if isinstance(value, dict):
            for key, item in value.items():
                yield key
                yield from keys(item)
        elif isinstance(value, list):
            for item in value:
                yield from keys(item)

    reference = ROOT / "docs" / "reference"
    # Every key of every shipped TOML file, and every key a scenario phase takes.
    files = _named(reference / "files.md")
    folders = [ROOT / "aircraft" / "scenarios", ROOT / "pipeline" / "data", ROOT / "robot" / "data"]
    shipped = {folder: sorted(folder.glob("*.toml")) for folder in folders}
    assert all(shipped.values()), shipped
    missing = sorted({f"{path.relative_to(ROOT)}: {key}" for paths in shipped.values()
                      for path in paths
                      for key in keys(tomllib.loads(path.read_text(encoding="utf-8")))
                      if key not in files})
    missing += [f"phase kind {kind}" for kind in PHASE_KINDS if kind not in files]
    missing += [f"phase kind {kind}: {field.name}" for kind, cls in PHASE_KINDS.items()
                for field in dataclasses.fields(cls)
                if not field.name.startswith("_") and field.name not in files]
    assert not missing, f"docs/reference/files.md does not name: {missing}"

    # Every table and column of a run database as the code creates it.
    with RunRecorder(tmp_path / "run.db") as runs:
        MotionRecorder(runs)
    db = sqlite3.connect(tmp_path / "run.db")
    tables = [row[0] for row in db.execute(
        "SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%'")]
    columns = {table: [row[1] for row in db.execute(f"PRAGMA table_info({table})")]
               for table in tables}
    db.close()
    assert len(tables) == 9, tables
    database = _named(reference / "database.md")
    missing = [table for table in tables if table not in database]
    missing += [f"{table}.{column}" for table in tables for column in columns[table]
                if column not in database]
    assert not missing, f"docs/reference/database.md does not name: {missing}"

    # Every key expression, role, message and field of the link.
    link = _named(reference / "link.md")
    text = (reference / "link.md").read_text(encoding="utf-8")
    suffixes = [getattr(Keys("P/C"), name).removeprefix("P/C/") for name, value in vars(Keys).items()
                if isinstance(value, property)]
    assert len(suffixes) == 7, suffixes
    missing = [f"key {suffix}" for suffix in suffixes if f"<prefix>/<cell>/{suffix}`" not in text]
    missing += [f"role {role}" for role in ROLES if role not in link]
    for name, message in link_pb2.DESCRIPTOR.message_types_by_name.items():
        missing += [f"message {name}"] if f"### `{name}`" not in text else []
        missing += [f"{name}.{field.name}" for field in message.fields if field.name not in link]
    assert not missing, f"docs/reference/link.md does not name: {missing}"

    # Every exit status of robocue.
    statuses = _named(reference / "exit-codes.md")
    missing = [f"{name} = {value}" for name, value in vars(exits).items()
               if name.startswith("EXIT_") and (str(value) not in statuses or name not in statuses)]
    assert not missing, f"docs/reference/exit-codes.md does not name: {missing}"
