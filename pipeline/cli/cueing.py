"""The cueing commands: ``robocue cue`` (a washout over a recording) and ``robocue tune``
(the genetic algorithm)."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from aircraft.flight_model import FRAME_DT
from aircraft.output_path import check_outputs
from pipeline.cli.options import (
    add_algorithm,
    add_cell,
    add_cueing,
    add_executor,
    add_known_future,
    add_tuning,
    cueing_config,
    known_future,
    load_cue_input,
    positive_int,
    scheduler_client,
    tuned_filters,
)
from pipeline.cli.progress import ProgressBar


def _count(episodes: int, seconds: float) -> str:
    return f"{episodes} ({seconds:.1f})"


def _cmd_cue(args: argparse.Namespace) -> int:
    from pipeline.chain.algorithms import MPC, describe, label, make_cueing
    from pipeline.cueing.cue_file import write_cues
    from pipeline.cueing.metrics import evaluate
    from pipeline.errors import CueInputError
    from robot.model.kinematics import RobotModel
    from robot.model.neutral_check import load_checked_cell

    filters = tuned_filters(args)
    source = Path(args.input)
    algorithm = label(args.algo, args.known_future)
    out = Path(args.out) if args.out else source.with_name(f"{source.stem}-{algorithm}-cues.csv")
    metrics_path = out.with_suffix(".metrics.json")
    future = known_future(args)
    check_outputs([source, args.filter, args.cueing, args.cell], files=[out, metrics_path],
                  dirs=[args.plot])
    config = cueing_config(args)
    label, samples = load_cue_input(source)
    if len(samples) < 2:
        raise CueInputError(f"{source}: {len(samples)} sample(s); at least 2 are needed")
    model = RobotModel(load_checked_cell(args.cell)) if args.algo == MPC else None
    stage = make_cueing(args.algo, config, model, filters=filters,
                        future=samples if future else None)
    series = stage.run(samples)
    dt = float(np.median(np.diff(series.t))) if len(series) > 1 else FRAME_DT
    measured = evaluate(series, config.vestibular.thresholds, config.budget,
                        config.tilt_rate_limit, dt)
    # What is written and what is printed are this one object.
    metrics = {"input": str(source), "algorithm": algorithm, **measured.to_json()}
    write_cues(series, out)
    metrics_path.write_text(json.dumps(metrics, indent=2))
    plots = []
    if args.plot:
        from pipeline.cueing.plots import plot_channels

        plots = plot_channels(series, Path(args.plot), f"{label}, {args.algo}",
                              config.tilt_rate_limit, config.vestibular.thresholds)
    if args.json:
        print(json.dumps(metrics, indent=2))
        return 0
    print(f"{label}: {describe(args.algo)}, {len(series)} frames -> {out} (metrics {metrics_path})")
    print(f"  {'channel':8} {'rho':>6} {'rho sensed':>10} {'err sensed':>10} {'delay s':>8} "
          f"{'false (s)':>12} {'missed (s)':>12} {'reversed (s)':>13}")
    for axis, c in metrics["channels"].items():
        print(f"  {axis:8} {c['correlation']:6.3f} {c['perceived_correlation']:10.3f} "
              f"{c['perceived_rms_error']:10.3f} {c['delay_s']:8.2f} "
              f"{_count(c['false_cues'], c['false_cue_s']):>12} "
              f"{_count(c['missing_cues'], c['missing_cue_s']):>12} "
              f"{_count(c['reversals'], c['reversed_cue_s']):>13}")
    print("  (false: sensed in the simulator only; missed: in the aircraft only; reversed: both,"
          " opposite signs; episodes and their seconds, at the vestibular thresholds)")
    ws = metrics["workspace"]
    print(f"  total perceived error {metrics['total_perceived_rms_error']:.3f} (threshold units)")
    print("  peak displacement    " + ", ".join(f"{v:.3f}" for v in ws["peak_displacement_m"])
          + " m (budget " + ", ".join(f"{v:g}" for v in ws["budget_displacement_m"]) + ")")
    print("  peak rotation        " + ", ".join(f"{math.degrees(v):.2f}" for v in ws["peak_rotation_rad"])
          + " deg (budget " + ", ".join(f"{math.degrees(v):g}" for v in ws["budget_rotation_rad"])
          + ")")
    print(f"  peak tilt rate       {math.degrees(ws['peak_tilt_rate_rad_s']):.3f} deg/s "
          f"(limit {math.degrees(ws['tilt_rate_limit_rad_s']):g})")
    print(f"  inside budget        {'yes' if ws['inside_budget'] else 'NO'}")
    if series.events:
        print(f"  events               {len(series.events)} (first: {series.events[0].message})")
    for path in plots:
        print(f"  plot                 {path}")
    return 0


def _cmd_tune(args: argparse.Namespace) -> int:
    from pipeline.cueing.washouts.filter_set import FilterSet
    from pipeline.cueing.washouts.ga import load_tuned_filters
    from pipeline.cueing.washouts.optimal import OptimalWashout
    from pipeline.tuning.config import load_tuning
    from pipeline.tuning.objective import INFEASIBLE
    from pipeline.tuning.tune import settling_time, tune, tuning_input

    check_outputs([*args.inputs, args.holdout, args.tuning, args.cueing, args.filter],
                  files=[args.out], dirs=[args.report])
    config = cueing_config(args)
    tuning = load_tuning(Path(args.tuning) if args.tuning else None)
    overrides = {k: v for k, v in (("generations", args.generations), ("seed", args.seed))
                 if v is not None}
    if overrides:
        from dataclasses import replace

        tuning = replace(tuning, ga=replace(tuning.ga, **overrides))
    base = (load_tuned_filters(Path(args.filter)) if args.filter
            else FilterSet.from_optimal(OptimalWashout(config.optimal)))
    minimum = settling_time(base)
    inputs = [tuning_input(label, samples, config, minimum)
              for label, samples in (load_cue_input(Path(p)) for p in args.inputs)]
    holdout = None
    if args.holdout:
        label, samples = load_cue_input(Path(args.holdout))
        holdout = tuning_input(label, samples, config, minimum)
    bar = ProgressBar(tuning.ga.generations, "tuning", unit="gen")

    def progress(generation: int, best: float, mean: float) -> None:
        bar.update(generation, f"gen {generation} best {best:.4f} mean {mean:.4f}")

    try:
        if args.sequential:
            outcome = tune(inputs, base, config, tuning, progress, workers=1)
        else:
            from distributed import KilledWorker

            from pipeline.errors import RunError
            from pipeline.evaluate.batch import local_client

            try:
                with (scheduler_client(args.scheduler) if args.scheduler
                      else local_client(args.workers)) as client:
                    outcome = tune(inputs, base, config, tuning, progress, client=client)
            except KilledWorker as exc:
                raise RunError(f"a Dask worker died on every attempt at a generation: "
                               f"{exc}") from None
    finally:
        bar.close()
    result = outcome.result
    out = Path(args.out)
    out.write_text(outcome.filters.to_toml(
        f"robocue tune: GA-tuned optimal washout, {result.generations} generations, seed "
        f"{tuning.ga.seed}\ninputs: {', '.join(i.name for i in inputs)}\nobjective "
        f"{result.objective:.6g} (LQR {outcome.start_objective:.6g})"))
    print(f"tuned on {len(inputs)} input(s) in {outcome.seconds:.1f} s: {result.generations} "
          f"generations of {tuning.ga.population}, {outcome.filters.genes} genes")
    def shown(value: float) -> str:
        return f"{value:.5f}" if value < INFEASIBLE else "outside the limits"

    print(f"  objective {shown(result.objective)} (LQR filter {shown(outcome.start_objective)}; "
          "the tuned filter may not reach further than the LQR filter)")
    for name, before, after in outcome.per_input:
        print(f"  {name:32.32} LQR {shown(before)}  tuned {shown(after)}")
    print(f"  filter file          {out}")
    if args.report:
        from pipeline.tuning.report import write_report

        for path in write_report(Path(args.report), inputs, holdout, base, outcome.filters, config):
            print(f"  report               {path}")
    return 0


def register(sub) -> None:
    """Adds this family's commands to the ``robocue`` parser's subcommands."""
    p = sub.add_parser("cue", help="run a motion-cueing algorithm over a recording",
                       description="Run a washout filter over a recorded run (RUN.db, the latest "
                       "run) or a CSV in the documented layout; write the cue series as CSV and "
                       "the metrics as JSON.")
    p.add_argument("input", metavar="INPUT", help="run database (.db) or aircraft CSV (.csv)")
    add_algorithm(p)
    add_known_future(p)
    add_cueing(p, former="--config")
    add_cell(p)
    p.add_argument("--out", metavar="OUT.csv",
                   help="cue series (default: INPUT-ALGO-cues.csv; metrics beside it as .metrics.json)")
    p.add_argument("--plot", metavar="DIR", help="write one PNG figure per channel into DIR")
    p.add_argument("--json", action="store_true", help="print the metrics as JSON")
    p.set_defaults(func=_cmd_cue)
    p = sub.add_parser("tune", help="tune the optimal washout with the genetic algorithm",
                       description="Tune the LQR optimal washout's transfer functions with the "
                       "thesis's genetic algorithm on one or more recordings (run databases or "
                       "aircraft CSVs) and write the filter file that 'robocue cue --algo ga "
                       "--filter' runs.")
    p.add_argument("inputs", nargs="+", metavar="INPUT", help="run database (.db) or aircraft CSV")
    p.add_argument("--out", required=True, metavar="FILTER.toml", help="filter file to write")
    p.add_argument("--generations", type=positive_int, metavar="N", help="generation limit")
    p.add_argument("--seed", type=int, metavar="S", help="random seed (same seed, same result)")
    add_tuning(p, former="--config")
    add_cueing(p)
    p.add_argument("--filter", metavar="FILTER.toml", help="start from this filter file, not the LQR design")
    p.add_argument("--holdout", metavar="INPUT", help="an input kept out of the tuning, for the report")
    p.add_argument("--report", metavar="DIR", help="write the comparison figures and tables into DIR")
    add_executor(p)
    p.set_defaults(func=_cmd_tune)
