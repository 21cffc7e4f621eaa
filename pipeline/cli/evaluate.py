"""``robocue evaluate``: flights × cueing algorithms × cueing configurations through the
chain, measured on the delivered motion, on a Dask cluster (a local one by default)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from aircraft.output_path import check_outputs
from pipeline.cli.options import add_cell, add_executor, load_cue_input, scheduler_client
from pipeline.cli.progress import ProgressBar
from pipeline.errors import CueInputError


def _names(text: str) -> list[str]:
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise argparse.ArgumentTypeError("expected one or more comma-separated names")
    return names


def _checked(args: argparse.Namespace):
    """The matrix's cells, every input read once here so that a bad one is a one-line error
    before any cell runs."""
    from aircraft.scenario import load_scenario, shipped_scenarios
    from pipeline.chain.algorithms import needs_filter, parse_label
    from pipeline.cueing.config import load_config
    from pipeline.evaluate.batch import FlightSource, matrix
    from robot.model.neutral_check import load_checked_cell

    scenarios = {"all": list(shipped_scenarios()), "none": []}.get(",".join(args.scenarios),
                                                                   args.scenarios)
    for name in scenarios:
        load_scenario(name)
    # A scenario file by its absolute path (a worker may run elsewhere); a shipped one by name.
    named = [(str(Path(n).resolve()) if Path(n).is_file() else n, n) for n in scenarios]
    recordings = args.recordings or []
    for path in recordings:
        _, samples = load_cue_input(Path(path))
        if len(samples) < 2:
            raise CueInputError(f"{path}: {len(samples)} sample(s); at least 2 are needed")
    for algo in args.algos:
        try:
            base, _ = parse_label(algo)
        except ValueError as exc:
            raise CueInputError(str(exc)) from None
        if needs_filter(base) and not args.filter:
            raise CueInputError(f"--algos {algo} needs --filter FILTER.toml (written by robocue tune)")
    if args.filter:
        from pipeline.cueing.washouts.ga import load_tuned_filters

        load_tuned_filters(Path(args.filter))
    configurations = args.cueing or [None]
    for path in configurations:
        load_config(Path(path) if path else None)
    load_checked_cell(Path(args.cell) if args.cell else None)
    flights = ([FlightSource("scenario", n, given) for n, given in named]
               + [FlightSource("recording", str(Path(p).resolve()), p) for p in recordings])
    if not flights:
        raise CueInputError("nothing to evaluate: give --scenarios or --recordings")
    return matrix(flights, args.algos, [str(Path(c).resolve()) if c else None
                                        for c in configurations],
                  str(Path(args.cell).resolve()) if args.cell else None,
                  str(Path(args.filter).resolve()) if args.filter else None,
                  labels=configurations)


def _scenario_files(args: argparse.Namespace) -> list[str]:
    return [n for n in args.scenarios if Path(n).is_file()]


def _cmd_evaluate(args: argparse.Namespace) -> int:
    from pipeline.evaluate.batch import local_client, run_on_dask, run_sequential
    from pipeline.evaluate.report import lines, write_html, write_json

    check_outputs([args.filter, args.cell, *(args.cueing or []), *(args.recordings or []),
                   *_scenario_files(args)], files=[args.json, args.html])
    cells = _checked(args)
    bar = ProgressBar(len(cells), "evaluate", unit="cells")
    try:
        if args.sequential:
            results = run_sequential(cells, bar.update)
        elif args.scheduler:
            with scheduler_client(args.scheduler) as client:
                results = run_on_dask(cells, client, bar.update)
        else:
            with local_client(args.workers) as client:
                results = run_on_dask(cells, client, bar.update)
    finally:
        bar.close()
    for line in lines(results):
        print(line)
    if args.json:
        write_json(results, Path(args.json))
        print(f"  json   {args.json}")
    if args.html:
        write_html(results, Path(args.html))
        print(f"  html   {args.html}")
    failed = [r for r in results if r.error]
    if failed:
        print(f"robocue: error: {len(failed)} of {len(results)} cells failed (see the table)",
              file=sys.stderr)
        return 1
    return 0


def register(sub) -> None:
    """Adds ``evaluate`` to the ``robocue`` parser's subcommands."""
    p = sub.add_parser(
        "evaluate", help="a matrix of flights × algorithms × cueing configurations, on Dask",
        description="Run every flight (shipped scenarios, recorded runs) through the chain "
        "with every algorithm and cueing configuration, measure what the robot delivers "
        "against the aircraft (total sensed error and its ratio to the optimal washout's, "
        "correlation, reversals, limits, margin, robot events) and write one table "
        "(terminal, --json, --html). The cells run on a local Dask cluster (one worker a "
        "core), on an existing one (--scheduler), or in this process (--sequential): the "
        "same numbers either way.")
    p.add_argument("--scenarios", type=_names, default=["all"], metavar="S,S",
                   help="shipped scenarios or scenario files (default: all shipped); "
                   "--scenarios none for recordings only")
    p.add_argument("--recordings", nargs="+", metavar="RUN.db",
                   help="recorded runs (run databases, the latest run of each, or aircraft CSVs)")
    p.add_argument("--algos", type=_names, default=["classical", "optimal"], metavar="A,A",
                   help="algorithms: classical, optimal, ga (with --filter), mpc, mpc+future "
                   "(default classical,optimal)")
    p.add_argument("--cueing", action="append", metavar="FILE",
                   help="a cueing configuration over the shipped one; repeat for several "
                   "(default: the shipped one)")
    p.add_argument("--filter", metavar="FILTER.toml", help="the filter file of ga")
    add_cell(p)
    add_executor(p)
    p.add_argument("--json", metavar="FILE", help="write the table as JSON")
    p.add_argument("--html", metavar="FILE", help="write the table as an HTML page")
    p.set_defaults(func=_cmd_evaluate)
