"""What the command families share: argument types, the options that mean the same in every
command (defined once here), and the inputs several commands read."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from pipeline.cli.exits import EXIT_USAGE
from pipeline.cueing.washouts.registry import ALGORITHMS, REGISTRY
from pipeline.errors import CueInputError


class Parser(argparse.ArgumentParser):
    """argparse's parser, its errors one line and exit 2, as argparse does, minus the usage."""

    def error(self, message: str) -> None:
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see --help)\n")


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: '{text}'") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be positive: '{text}'")
    return value


def finite(text: str) -> float:
    """The type of every numeric argument: NaN and infinities are refused like words."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: '{text}'") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"not a finite number: '{text}'")
    return value


def in_range(lo: float, hi: float, unit: str, open_lo: bool = False):
    """A :func:`finite` type limited to [lo, hi] (to (lo, hi] when ``open_lo``)."""
    def parse(text: str) -> float:
        value = finite(text)
        if value < lo or value > hi or (open_lo and value == lo):
            bracket = "(" if open_lo else "["
            raise argparse.ArgumentTypeError(f"must be in {bracket}{lo:g}, {hi:g}] {unit}: '{text}'")
        return value
    return parse


def positive_seconds(text: str) -> float:
    try:
        value = finite(text)
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(f"not a number of seconds: '{text}'") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive number of seconds: '{text}'")
    return value


# -- options that mean the same in every command --------------------------------------------

def add_algorithm(parser: argparse.ArgumentParser) -> None:
    """``--algo`` (from the washout registry) and ``--filter``, the filter file ``ga`` runs."""
    parser.add_argument("--algo", choices=ALGORITHMS, default="optimal",
                        help="cueing algorithm: " + "; ".join(
                            f"{a.name}: {a.summary}" for a in REGISTRY.values()))
    parser.add_argument("--filter", metavar="FILTER.toml",
                        help="the filter file of --algo ga (written by robocue tune)")


def add_cell(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--cell", metavar="FILE", help="cell description (default: the shipped cell)")


def add_link(parser: argparse.ArgumentParser) -> None:
    """``--link``: the link file the bridge and the mock controller start from."""
    parser.add_argument("--link", metavar="FILE",
                        help="link configuration the bridge and the mock controller start from "
                        "(default: the shipped one; on loopback its addresses and ports are "
                        "replaced by free ones)")


def link_file(args: argparse.Namespace) -> Path | None:
    """The ``--link`` file, read once here so that a bad one is a one-line error before any
    process starts (None: the shipped one)."""
    if not args.link:
        return None
    from robot.link.config import load_link

    load_link(Path(args.link))
    return Path(args.link)


def add_json(parser: argparse.ArgumentParser, what: str = "the report") -> None:
    parser.add_argument("--json", action="store_true", help=f"print {what} as JSON")


# -- inputs several commands read -----------------------------------------------------------

def tuned_filters(args: argparse.Namespace):
    """The filter set of ``--filter`` (None without one); an algorithm that needs one and is
    given none is a usage error, not a silent fallback."""
    if args.filter:
        from pipeline.cueing.washouts.ga import load_tuned_filters

        return load_tuned_filters(Path(args.filter))
    if REGISTRY[args.algo].needs_filter:
        raise CueInputError(f"--algo {args.algo} needs --filter FILTER.toml (written by robocue tune)")
    return None


def default_database(scenario: str) -> Path:
    """SCENARIO.db in the current directory: a plain file name, whatever the scenario's
    own name holds (a scenario given as a path is named by its file's stem)."""
    return Path(f"{Path(scenario).stem}.db")


def load_cue_input(path: Path) -> tuple[str, list]:
    """(label, samples) from a run database or a CSV in the documented layout."""
    from aircraft.csv_layout import read_csv
    from aircraft.recording import read_run

    if path.suffix.lower() == ".csv":
        from aircraft.csv_layout import unit_warnings

        # Non-finite values are the cueing stage's to guard (hold, return to neutral, event).
        samples = read_csv(path, allow_non_finite=True)
        for warning in unit_warnings(samples):
            print(f"robocue: warning: {path}: {warning}", file=sys.stderr)
        return path.stem, samples
    info, samples = read_run(path)
    return f"{info.scenario} (run {info.id})", samples
