"""The ``robocue`` command: one parser, a module per command family, one exit-status map
(:mod:`pipeline.cli.exits`)."""

from __future__ import annotations

import argparse
import signal
import sys
import threading

from pipeline.cli import cueing, evaluate, fidelity, flight, link, robot, run, view
from pipeline.cli.exits import Terminated, exit_status
from pipeline.cli.extras import check as check_extras
from pipeline.cli.options import Parser

FAMILIES = (flight, cueing, fidelity, evaluate, run, view, robot, link)
"""The command families, in the order ``robocue --help`` lists their commands."""


def _terminate(signum: int, _frame) -> None:
    # Once: a second SIGTERM ends the process at once (its child processes still stop,
    # see robot/link/lifeline.py).
    signal.signal(signum, signal.SIG_DFL)
    raise Terminated("stopped by SIGTERM")


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="robocue", description="Motion pipeline for a robot-based flight "
                    "simulator: JSBSim flights, motion cueing, robot motion.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser,
                                metavar="COMMAND")
    for family in FAMILIES:
        family.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    # Signal handlers belong to the main thread (main() called from another is left as is).
    handles_sigterm = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _terminate) if handles_sigterm else None
    try:
        check_extras(args)
        return args.func(args)
    except (Exception, KeyboardInterrupt) as exc:
        known = exit_status(exc)
        if known is None:
            raise
        status, line = known
        print(line, file=sys.stderr)
        return status
    finally:
        if handles_sigterm:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())
