"""Whether two run databases hold the same joint commands and cues, bit for bit.

    .venv/bin/python tools/compare_runs.py A.db B.db [--run-a ID] [--run-b ID]

A SHA-256 over every row of ``joint_commands`` (t, track, q1..q6) and of ``cues`` of one run
of each database, in time order, compared; prints the row counts and "identical" or the
first row that differs. Exit 0 if both tables are identical, 1 if not. Used to check that a
change which should not move the robot does not (the latest run of each by default).
"""

from __future__ import annotations

import argparse
import hashlib
import sqlite3
import sys

TABLES = {"joint_commands": "t, track, q1, q2, q3, q4, q5, q6",
          "cues": "frame, t, x, y, z, roll, pitch, yaw, ac_x, ac_y, ac_z, ac_roll, ac_pitch, "
                  "ac_yaw, sim_x, sim_y, sim_z, sim_roll, sim_pitch, sim_yaw"}


def rows(path: str, table: str, run: int | None) -> list[tuple]:
    db = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
    try:
        if run is None:
            run = db.execute("SELECT MAX(id) FROM runs").fetchone()[0]
        return db.execute(f"SELECT {TABLES[table]} FROM {table} WHERE run_id = ? ORDER BY 1, 2",
                          (run,)).fetchall()
    finally:
        db.close()


def digest(values: list[tuple]) -> str:
    h = hashlib.sha256()
    for row in values:
        h.update(repr(row).encode())
    return h.hexdigest()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("a")
    parser.add_argument("b")
    parser.add_argument("--run-a", type=int)
    parser.add_argument("--run-b", type=int)
    args = parser.parse_args(argv)
    same = True
    for table in TABLES:
        a, b = rows(args.a, table, args.run_a), rows(args.b, table, args.run_b)
        if digest(a) == digest(b):
            print(f"{table}: {len(a)} rows, identical")
            continue
        same = False
        pairs = zip(a, b, strict=False)  # the shorter one's rows, then the lengths differ
        first = next((k for k, (x, y) in enumerate(pairs) if x != y), min(len(a), len(b)))
        print(f"{table}: {len(a)} and {len(b)} rows, different from row {first}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
