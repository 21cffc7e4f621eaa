"""What the command families share: argument types, the options that mean the same in every
command (defined once here), and the inputs several commands read."""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import sys
from pathlib import Path

from pipeline.chain.algorithms import ALGORITHMS, SUMMARIES, needs_filter
from pipeline.cli.exits import EXIT_USAGE
from pipeline.errors import CueInputError, RunError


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
    """``--algo`` (the washouts of the registry and the MPC) and ``--filter``, the filter
    file ``ga`` runs."""
    parser.add_argument("--algo", choices=ALGORITHMS, default="optimal",
                        help="cueing algorithm: " + "; ".join(
                            f"{name}: {summary}" for name, summary in SUMMARIES.items()))
    parser.add_argument("--filter", metavar="FILTER.toml",
                        help="the filter file of --algo ga (written by robocue tune)")


def _flightgear_address(text: str) -> tuple[str, int]:
    from aircraft.errors import OutputError
    from aircraft.flightgear import parse_address

    try:
        return parse_address(text)
    except OutputError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix(f"--flightgear {text!r}: ")) from None


def add_flightgear(parser: argparse.ArgumentParser) -> None:
    """``--flightgear HOST:PORT``: the aircraft's state to FlightGear every frame."""
    parser.add_argument("--flightgear", type=_flightgear_address, metavar="HOST:PORT",
                        help="send the aircraft's state every frame to FlightGear's native "
                        "FDM input there (fgfs --fdm=external "
                        "--native-fdm=socket,in,60,,PORT,udp)")


def add_known_future(parser: argparse.ArgumentParser) -> None:
    """``--known-future``: the MPC sees the whole scripted flight ahead (a bound, not causal)."""
    parser.add_argument("--known-future", action="store_true",
                        help="--algo mpc only: give the MPC the flight's known future (the "
                        "scenario flown beforehand; the bound any causal cueing can approach)")


def known_future(args: argparse.Namespace) -> bool:
    """``--known-future``, which only the MPC takes: with another algorithm a usage error."""
    if args.known_future and args.algo != "mpc":
        raise CueInputError(f"--known-future is an option of --algo mpc, not of --algo {args.algo}")
    return bool(args.known_future)


# Every file a command takes has one flag name in every command: --cueing (the cueing
# configuration, over pipeline/data/cueing.toml), --tuning (the tuning configuration, over
# pipeline/data/tuning.toml), --link (the link file, over robot/data/link.toml), --cell (a
# cell description, whole) and --filter (a filter file written by tune).


class _Renamed(argparse.Action):
    """A flag's former name, still taken (into the new flag's value) with a warning; not in
    the help."""

    def __init__(self, option_strings, dest, now: str, **kwargs):
        super().__init__(option_strings, dest, help=argparse.SUPPRESS, **kwargs)
        self.now = now

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        print(f"robocue: warning: {option_string} is now {self.now}", file=sys.stderr)
        setattr(namespace, self.dest, values)


def _file_option(parser: argparse.ArgumentParser, flag: str, help: str,
                 former: str | None = None) -> None:
    dest = flag.removeprefix("--")
    parser.add_argument(flag, metavar="FILE", help=help)
    if former is not None:
        parser.add_argument(former, dest=dest, metavar="FILE", action=_Renamed, now=flag)


def add_cueing(parser: argparse.ArgumentParser, former: str | None = None) -> None:
    """``--cueing``: a cueing configuration, any subset of the shipped one's keys."""
    _file_option(parser, "--cueing", "cueing configuration over the shipped "
                 "pipeline/data/cueing.toml (any subset of its keys)", former)


def add_tuning(parser: argparse.ArgumentParser, former: str | None = None) -> None:
    """``--tuning``: a tuning configuration, any subset of the shipped one's keys."""
    _file_option(parser, "--tuning", "tuning configuration (GA and objective weights) over "
                 "the shipped pipeline/data/tuning.toml (any subset of its keys)", former)


def add_cell(parser: argparse.ArgumentParser) -> None:
    """``--cell``: a cell description (whole: it describes one installation)."""
    _file_option(parser, "--cell", "cell description (default: the shipped robot/data/irb7600-cell.toml)")


def add_link(parser: argparse.ArgumentParser, loopback: bool = False,
             former: str | None = None) -> None:
    """``--link``: a link file, any subset of the shipped one's keys; ``loopback`` for the
    commands that start the bridge and the mock controller themselves."""
    where = ("; the bridge and the mock controller start from it on loopback, its addresses "
             "and ports replaced by free ones" if loopback else "")
    _file_option(parser, "--link", "link configuration over the shipped robot/data/link.toml "
                 f"(any subset of its keys){where}", former)


def cueing_config(args: argparse.Namespace):
    """The ``--cueing`` configuration (the shipped one without the flag)."""
    from pipeline.cueing.config import load_config

    return load_config(Path(args.cueing) if args.cueing else None)


def link_config(args: argparse.Namespace):
    """The ``--link`` configuration (the shipped one without the flag)."""
    from robot.link.config import load_link

    return load_link(Path(args.link) if args.link else None)


def link_file(args: argparse.Namespace) -> Path | None:
    """The ``--link`` file, read once here so that a bad one is a one-line error before any
    process starts (None: the shipped one)."""
    if not args.link:
        return None
    link_config(args)
    return Path(args.link)


def add_executor(parser: argparse.ArgumentParser) -> None:
    """Where batch work runs: ``--workers`` of a local Dask cluster (the default, one a
    core), ``--scheduler`` (an existing Dask cluster) or ``--sequential`` (this process)."""
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=positive_int, default=os.cpu_count() or 1,
                       help="workers of the local Dask cluster (default: one a core)")
    where.add_argument("--scheduler", metavar="ADDRESS", type=_scheduler_address,
                       help="an existing Dask scheduler (tcp://HOST:PORT) instead")
    where.add_argument("--sequential", action="store_true",
                       help="everything in this process, one after another")


def _scheduler_address(text: str) -> str:
    """A Dask scheduler's address (tcp://HOST:PORT), checked for its form."""
    from distributed.comm import parse_address

    try:
        scheme, location = parse_address(text, strict=True)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(
            f"not a scheduler address (tcp://HOST:PORT): {exc}") from None
    if scheme not in ("tcp", "tls", "inproc", "ucx", "ws", "wss") or ":" not in location:
        raise argparse.ArgumentTypeError(
            f"not a scheduler address (tcp://HOST:PORT): '{text}'")
    return text


@contextlib.contextmanager
def scheduler_client(address: str, timeout: float = 30.0):
    """A Dask client of the scheduler at ``address``; one that cannot be reached is a
    one-line error (exit 1)."""
    from distributed import Client

    try:
        client = Client(address, timeout=timeout)
    except (OSError, ValueError, TimeoutError) as exc:
        raise RunError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
    with client:
        yield client


def add_json(parser: argparse.ArgumentParser, what: str = "the report") -> None:
    parser.add_argument("--json", action="store_true", help=f"print {what} as JSON")


# -- inputs several commands read -----------------------------------------------------------

def tuned_filters(args: argparse.Namespace):
    """The filter set of ``--filter`` (None without one); an algorithm that needs one and is
    given none is a usage error, not a silent fallback."""
    if args.filter:
        from pipeline.cueing.washouts.ga import load_tuned_filters

        return load_tuned_filters(Path(args.filter))
    if needs_filter(args.algo):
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
