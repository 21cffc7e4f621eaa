"""``python -m robot.link bridge|mock-robot --link FILE [--cell FILE] [--cpu N] [--start ...]``:
the link's processes next to the controller, on the robot side alone (the launcher starts
them so). A bad file or value is one line, exit 2."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from robot.errors import RobotError
from robot.link.config import load_link
from robot.link.serving import serve_bridge, serve_mock
from robot.model.neutral_check import load_checked_cell


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m robot.link")
    parser.add_argument("process", choices=("bridge", "mock-robot"))
    parser.add_argument("--link", required=True, metavar="FILE")
    parser.add_argument("--cell", metavar="FILE")
    parser.add_argument("--cpu", type=int, metavar="N")
    parser.add_argument("--start", metavar="T,Q1,..,Q6")
    args = parser.parse_args(argv)
    try:
        config = load_link(Path(args.link))
        cell = load_checked_cell(Path(args.cell) if args.cell else None)
        if args.process == "bridge":
            return serve_bridge(config, cell, args.cpu)
        return serve_mock(config, cell, args.cpu, args.start)
    except RobotError as exc:
        print(f"robocue: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
