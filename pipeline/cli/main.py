"""The ``robocue`` command.

Exit status: 0 success; 1 a run that started but ended in an error (divergence, timeout);
2 a user mistake (unknown name, malformed file, bad arguments); 130 interrupted (SIGINT), 143
terminated (SIGTERM): both stop cleanly, a run recorded as 'interrupted'.
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
import threading
import warnings
from pathlib import Path

import numpy as np

from aircraft.catalog import aircraft_profile, supported_aircraft
from aircraft.csv_layout import write_csv
from aircraft.errors import AircraftError, FlightDiverged, RecordingError
from aircraft.flight import ScenarioTimeout, fly
from aircraft.flight_model import FRAME_RATE
from aircraft.output_path import check_outputs
from aircraft.recording import RunRecorder, check_run_database, read_run
from aircraft.scenario import load_scenario, shipped_scenarios
from aircraft.summary import summarise
from pipeline.cli.progress import ProgressBar
from pipeline.errors import PipelineError, RunError
from robot.errors import RobotError, UnreachablePose

EXIT_RUN_FAILED = 1
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130
EXIT_TERMINATED = 128 + signal.SIGTERM


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised wherever the main thread is, as Ctrl-C raises KeyboardInterrupt: every
    clean stop written for an interrupt (a run recorded as 'interrupted', its processes
    stopped, temporary and scratch directories removed) serves a termination too."""


def _terminate(signum: int, _frame) -> None:
    # Once: a second SIGTERM ends the process at once (its child processes still stop,
    # see robot/link/lifeline.py).
    signal.signal(signum, signal.SIG_DFL)
    raise Terminated("stopped by SIGTERM")


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2, as argparse does, minus usage
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see --help)\n")


def _cmd_scenarios(args: argparse.Namespace) -> int:
    rows = []
    for name in shipped_scenarios():
        scenario = load_scenario(name)
        rows.append({"name": name, "aircraft": scenario.aircraft,
                     "nominal_duration_s": scenario.nominal_duration,
                     "description": scenario.description})
    if args.json:
        print(json.dumps(rows, indent=2))
    else:
        width = max(len(r["name"]) for r in rows)
        for r in rows:
            print(f"{r['name']:<{width}}  {r['aircraft']:<6} {r['nominal_duration_s']:5.0f} s  "
                  f"{r['description']}")
    return 0


def _cmd_aircraft(args: argparse.Namespace) -> int:
    rows = [{"name": n, "engines": aircraft_profile(n).engines,
             "description": aircraft_profile(n).description} for n in supported_aircraft()]
    if args.json:
        print(json.dumps(rows, indent=2))
    else:
        for r in rows:
            print(f"{r['name']:<8} {r['description']}")
    return 0


def _jsbsim_factory(name: str):
    from aircraft.jsbsim_model import JSBSimFlightModel

    return JSBSimFlightModel(name)


def _default_database(scenario: str) -> Path:
    """SCENARIO.db in the current directory: a plain file name, whatever the scenario's
    own name holds (a scenario given as a path is named by its file's stem)."""
    return Path(f"{Path(scenario).stem}.db")


def _cmd_fly(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario)
    if args.aircraft is not None:
        scenario = scenario.with_aircraft(args.aircraft)
    out = Path(args.out) if args.out else _default_database(args.scenario)
    check_outputs([args.scenario, args.link], files=[out])
    check_run_database(out)
    created = not out.exists()
    expected = min(scenario.nominal_duration, args.duration or math.inf)
    progress = ProgressBar(expected, scenario.name,
                           enabled=False if args.realtime or args.json else None)
    on_frame, publishing = (lambda s, phase: progress.update(s.t, phase)), None
    if args.publish:
        publishing = _AircraftPublisher(args.link)
        on_frame = publishing.frame
    with RunRecorder(out) as recorder:
        try:
            result = fly(scenario, _jsbsim_factory, recorder=recorder, realtime=args.realtime,
                         on_frame=on_frame, until=args.duration)
        except AircraftError:
            if recorder.run_id is None and created:
                # Nothing was flown (the initial condition failed): leave no empty database.
                recorder.close()
                for suffix in ("", "-wal", "-shm"):
                    Path(f"{out}{suffix}").unlink(missing_ok=True)
            raise
        finally:
            progress.close()
            if publishing is not None:
                publishing.close()
    summary = summarise(result.samples, scenario.runway)
    pacing = result.pacing
    if args.json:
        td = summary.touchdown
        print(json.dumps({
            "database": str(out), "run_id": result.run_id, "scenario": scenario.name,
            "aircraft": scenario.aircraft, "frames": summary.frames,
            "duration_s": summary.duration, "nz_min": summary.nz_min, "nz_max": summary.nz_max,
            "touchdown": None if td is None else {
                "t_s": td.t, "x_m": td.x, "y_m": td.y, "sink_rate_m_s": td.sink_rate,
                "on_runway": scenario.runway.contains(td.x, td.y)},
            "late_frames": pacing.late, "worst_late_s": pacing.worst_late,
            "wall_s": pacing.wall,
        }, indent=2))
        return 0
    print(f"{scenario.name}: {scenario.aircraft}, recorded as run {result.run_id} in {out}")
    for line in summary.lines(scenario.runway):
        print(f"  {line}")
    if args.realtime:
        mean = pacing.wall / max(pacing.frames - 1, 1)
        print(f"  real time        mean frame {mean * 1000:.3f} ms, {pacing.late} late frames"
              + (f" (worst late by {pacing.worst_late * 1000:.1f} ms)" if pacing.late else ""))
    else:
        speed = summary.duration / pacing.wall if pacing.wall > 0 else math.inf
        print(f"  wall time        {pacing.wall:.2f} s ({speed:.0f}x real time)")
    return 0


class _AircraftPublisher:
    """``fly --publish``: every frame's aircraft state on Zenoh (no frame dropped)."""

    def __init__(self, link_path: str | None):
        import zenoh

        from robot.link.config import load_link
        from robot.link.messages import Stamper
        from robot.link.zenoh_session import Keys, open_session

        config = load_link(Path(link_path) if link_path else None)
        self._session = open_session(config)
        self._publisher = self._session.declare_publisher(
            Keys.of(config).aircraft_state, express=True,
            congestion_control=zenoh.CongestionControl.BLOCK)
        self._stamper = Stamper()

    def frame(self, sample, _phase) -> None:
        from robot.link.messages import encode_aircraft_state

        self._publisher.put(encode_aircraft_state(sample, self._stamper))

    def close(self) -> None:
        self._publisher.undeclare()
        self._session.close()


def _cmd_export(args: argparse.Namespace) -> int:
    check_outputs([args.database], files=[args.csv])
    info, samples = read_run(Path(args.database), args.run)
    rows = write_csv(samples, Path(args.csv))
    print(f"run {info.id} ({info.scenario}, {info.status}): {rows} rows written to {args.csv}")
    return 0


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: '{text}'") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be positive: '{text}'")
    return value


def _finite(text: str) -> float:
    """The type of every numeric argument: NaN and infinities are refused like words."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: '{text}'") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"not a finite number: '{text}'")
    return value


def _in_range(lo: float, hi: float, unit: str, open_lo: bool = False):
    """A :func:`_finite` type limited to [lo, hi] (to (lo, hi] when ``open_lo``)."""
    def parse(text: str) -> float:
        value = _finite(text)
        if value < lo or value > hi or (open_lo and value == lo):
            bracket = "(" if open_lo else "["
            raise argparse.ArgumentTypeError(f"must be in {bracket}{lo:g}, {hi:g}] {unit}: '{text}'")
        return value
    return parse


def _positive_seconds(text: str) -> float:
    try:
        value = _finite(text)
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(f"not a number of seconds: '{text}'") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive number of seconds: '{text}'")
    return value


def _load_cue_input(path: Path) -> tuple[str, list]:
    """(label, samples) from a run database or a CSV in the documented layout."""
    from aircraft.csv_layout import read_csv

    if path.suffix.lower() == ".csv":
        from aircraft.csv_layout import unit_warnings

        # Non-finite values are the cueing stage's to guard (hold, return to neutral, event).
        samples = read_csv(path, allow_non_finite=True)
        for warning in unit_warnings(samples):
            print(f"robocue: warning: {path}: {warning}", file=sys.stderr)
        return path.stem, samples
    info, samples = read_run(path)
    return f"{info.scenario} (run {info.id})", samples


def _cmd_cue(args: argparse.Namespace) -> int:
    from pipeline.cueing.config import load_config
    from pipeline.cueing.cue_file import write_cues
    from pipeline.cueing.metrics import evaluate
    from pipeline.cueing.washouts.registry import make_stage
    from pipeline.errors import CueInputError

    source = Path(args.input)
    out = Path(args.out) if args.out else source.with_name(f"{source.stem}-{args.algo}-cues.csv")
    metrics_path = out.with_suffix(".metrics.json")
    check_outputs([source, args.filter, args.config], files=[out, metrics_path], dirs=[args.plot])
    config = load_config(Path(args.config) if args.config else None)
    label, samples = _load_cue_input(source)
    if len(samples) < 2:
        raise CueInputError(f"{source}: {len(samples)} sample(s); at least 2 are needed")
    filters = None
    if args.filter:
        from pipeline.cueing.washouts.ga import load_tuned_filters

        filters = load_tuned_filters(Path(args.filter))
    elif args.algo == "ga":
        raise CueInputError("--algo ga needs --filter FILTER.toml (written by robocue tune)")
    stage = make_stage(args.algo, config, filters=filters)
    series = stage.run(samples)
    dt = float(np.median(np.diff(series.t))) if len(series) > 1 else 1 / 60
    metrics = evaluate(series, config.vestibular.thresholds, config.budget,
                       config.tilt_rate_limit, dt)
    metrics = {"input": str(source), "algorithm": args.algo, **metrics}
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
    print(f"{label}: {args.algo} washout, {len(series)} frames -> {out} (metrics {metrics_path})")
    print(f"  {'channel':8} {'rho':>6} {'rho sensed':>10} {'err sensed':>10} {'delay s':>8} "
          f"{'false s':>8} {'missing s':>9} {'reversed s':>10}")
    for axis, c in metrics["channels"].items():
        print(f"  {axis:8} {c['correlation']:6.3f} {c['perceived_correlation']:10.3f} "
              f"{c['perceived_rms_error']:10.3f} {c['delay_s']:8.2f} {c['false_cue_s']:8.1f} "
              f"{c['missing_cue_s']:9.1f} {c['reversed_cue_s']:10.1f}")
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


def _cmd_run(args: argparse.Namespace) -> int:
    from pipeline.chain.report import write_run_report
    from pipeline.chain.run import run
    from pipeline.cueing.config import load_config
    from robot.motion.neutral_check import load_checked_cell

    config = load_config(Path(args.config) if args.config else None)
    filters = None
    if args.filter:
        from pipeline.cueing.washouts.ga import load_tuned_filters

        filters = load_tuned_filters(Path(args.filter))
    elif args.algo == "ga":
        from pipeline.errors import CueInputError

        raise CueInputError("--algo ga needs --filter FILTER.toml (written by robocue tune)")
    cell = load_checked_cell(args.cell)
    scenario = load_scenario(args.scenario)
    out = Path(args.out) if args.out else _default_database(args.scenario)
    report_path = Path(args.report) if args.report else out.with_suffix(".html")
    # Before the run, not after it: a report that cannot be written would lose the run's end.
    check_outputs([args.scenario, args.config, args.filter, args.cell], files=[out, report_path])
    check_run_database(out)
    bar = ProgressBar(scenario.nominal_duration, "run")
    try:
        outcome = run(args.scenario, config, cell, out, args.algo, filters, args.realtime,
                      lambda t: bar.update(t, f"t = {t:.0f} s"))
    finally:
        bar.close()
    report = write_run_report(report_path, outcome, cell)
    s = outcome.summary
    latency = s["stage_latency"]
    print(f"{s['scenario']}: {s['frames']} frames ({s['duration_s']:.1f} s) through the whole chain "
          f"-> {out} (run {s['run_id']})")
    print("  sensed correlation   " + ", ".join(f"{a} {c['perceived_correlation']:.2f}"
                                               for a, c in s["fidelity"].items()))
    print(f"  total sensed error   {s['total_perceived_rms_error']:.3f} (threshold units)")
    print("  peak displacement    " + ", ".join(f"{v:.3f}" for v in s["workspace"]["peak_displacement_m"])
          + " m; inside budget " + ("yes" if s["workspace"]["inside_budget"] else "NO"))
    print(f"  closest to a limit   axis {s['closest_to_a_limit']['axis']} at "
          f"{s['closest_to_a_limit']['fraction_of_range'] * 100:.1f} % of its range; "
          f"limit violations {s['limit_violations']}")
    print(f"  closest to obstacle  {s['closest_to_an_obstacle_m']:.3f} m; "
          f"setpoints inside the margin {s['inside_collision_margin']}")
    print(f"  controller           {s['controller']['faults']} faults, "
          f"{s['controller']['missed_replies']} cycles without a reply of {s['controller']['cycles']}")
    bridge = s["bridge"]
    print(f"  bridge               {bridge['limit_stops']} limit and {bridge['clearance_stops']} "
          f"clearance stops, {bridge['commands_refused']} commands refused, "
          f"{bridge['commands_late']} late, {bridge['commands_lost']} lost, "
          f"{bridge['internal_errors']} internal errors")
    print("  cost per frame p99   " + ", ".join(f"{name.replace('_', ' ')} {v['p99_us']:.0f} us"
                                               for name, v in latency.items()))
    print(f"  report               {report}")
    return EXIT_RUN_FAILED if outcome.failures else 0


def _cmd_tune(args: argparse.Namespace) -> int:
    from pipeline.cueing.config import load_config
    from pipeline.cueing.washouts.filter_set import FilterSet
    from pipeline.cueing.washouts.ga import load_tuned_filters
    from pipeline.cueing.washouts.optimal import OptimalWashout
    from pipeline.tuning.config import load_tuning
    from pipeline.tuning.objective import INFEASIBLE
    from pipeline.tuning.tune import settling_time, tune, tuning_input

    check_outputs([*args.inputs, args.holdout, args.config, args.cueing, args.filter],
                  files=[args.out], dirs=[args.report])
    config = load_config(Path(args.cueing) if args.cueing else None)
    tuning = load_tuning(Path(args.config) if args.config else None)
    overrides = {k: v for k, v in (("generations", args.generations), ("seed", args.seed))
                 if v is not None}
    if overrides:
        from dataclasses import replace

        tuning = replace(tuning, ga=replace(tuning.ga, **overrides))
    base = (load_tuned_filters(Path(args.filter)) if args.filter
            else FilterSet.from_optimal(OptimalWashout(config.optimal)))
    minimum = settling_time(base)
    inputs = [tuning_input(label, samples, config, minimum)
              for label, samples in (_load_cue_input(Path(p)) for p in args.inputs)]
    holdout = None
    if args.holdout:
        label, samples = _load_cue_input(Path(args.holdout))
        holdout = tuning_input(label, samples, config, minimum)
    bar = ProgressBar(tuning.ga.generations, "tuning")

    def progress(generation: int, best: float, mean: float) -> None:
        bar.update(generation, f"gen {generation} best {best:.4f} mean {mean:.4f}")

    try:
        outcome = tune(inputs, base, config, tuning, progress)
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


def _cmd_robot_fk(args: argparse.Namespace) -> int:
    from scipy.spatial.transform import Rotation

    from robot.model.kinematics import RobotModel
    from robot.motion.neutral_check import load_checked_cell

    cell = load_checked_cell(args.cell)
    track = cell.track_neutral if args.track is None else args.track / 1000
    q = np.array([track, *(math.radians(v) for v in args.joints)])
    pose = RobotModel(cell).pose(q, args.frame)
    rotation = Rotation.from_matrix(pose[:3, :3])
    x, y, z, w = rotation.as_quat()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # gimbal lock at pitch ±90°: the roll is then set to 0
        yaw, pitch, roll = rotation.as_euler("ZYX", degrees=True)
    print(json.dumps({
        "frame": args.frame, "track_mm": track * 1000, "joints_deg": list(args.joints),
        "position_mm": (pose[:3, 3] * 1000).tolist(),
        "quaternion_wxyz": [w, x, y, z],
        "euler_zyx_deg": {"yaw": yaw, "pitch": pitch, "roll": roll},
    }, indent=2))
    return 0


def _cmd_robot_ik(args: argparse.Namespace) -> int:
    from scipy.spatial.transform import Rotation

    from robot.errors import UnreachablePose
    from robot.model.kinematics import RobotModel
    from robot.motion.ik import HeadIK
    from robot.motion.neutral_check import load_checked_cell

    cell = load_checked_cell(args.cell)
    x, y, z, roll, pitch, yaw = args.pose
    target = np.eye(4)
    target[:3, :3] = Rotation.from_euler("ZYX", [yaw, pitch, roll], degrees=True).as_matrix()
    target[:3, 3] = np.array((x, y, z)) / 1000
    result = HeadIK(RobotModel(cell), args.frame).solve(
        target, track=None if args.track is None else args.track / 1000)
    if not result.reached:
        raise UnreachablePose(f"pose not reachable: closest is {result.position_error_mm:.1f} mm "
                              f"and {result.rotation_error_deg:.2f} deg away")
    print(json.dumps({
        "frame": args.frame, "track_mm": result.q[0] * 1000,
        "joints_deg": [math.degrees(v) for v in result.q[1:]],
        "residual_mm": result.position_error_mm, "residual_deg": result.rotation_error_deg,
        "iterations": result.iterations,
    }, indent=2))
    return 0


def _cmd_workspace(args: argparse.Namespace) -> int:
    from pipeline.cueing.config import load_config
    from robot.cell import load_cell
    from robot.model.collision import CollisionFilter
    from robot.model.kinematics import RobotModel
    from robot.motion.workspace import (
        AXES,
        envelope_score,
        head_envelope,
        largest_rectangle,
        recommend_neutral,
        wrist_space,
    )

    check_outputs([args.cell], dirs=[args.out])
    # Unchecked: the workspace is where a new neutral pose is looked for.
    cell = load_cell(args.cell)
    model = RobotModel(cell)
    budget_cfg = load_config().budget
    budget = np.array([*budget_cfg.displacement, *budget_cfg.rotation])
    envelope = head_envelope(model, cell.neutral)
    neutral, best_envelope, best_score = recommend_neutral(model, budget)
    space = wrist_space(model, CollisionFilter(model), args.step)
    window = math.radians(args.window)
    near2 = np.abs(space.q2 - cell.neutral[2]) <= window + 1e-9
    near3 = np.abs(space.q3 - cell.neutral[3]) <= window + 1e-9
    everywhere = space.free[np.ix_(near2, near3)].all(axis=(0, 1))
    rect = largest_rectangle(everywhere)
    deg = np.degrees
    wrist = None
    if rect is not None:
        q4, q5 = space.q4[rect[0]], space.q5[rect[1]]
        wrist = {"q4_deg": [float(deg(q4[0])), float(deg(q4[-1]))],
                 "q5_deg": [float(deg(q5[0])), float(deg(q5[-1]))]}

    def reach(env):
        return {a: {"minus": float(env.minus[k] if k < 3 else deg(env.minus[k])),
                    "plus": float(env.plus[k] if k < 3 else deg(env.plus[k]))}
                for k, a in enumerate(AXES)}

    report = {
        "neutral_deg": [float(v) for v in deg(cell.neutral[1:])], "neutral_track_mm": cell.neutral[0] * 1000,
        "envelope": reach(envelope), "score": envelope_score(envelope, budget),
        "recommended_neutral_deg": [float(v) for v in deg(neutral[1:])],
        "recommended_envelope": reach(best_envelope), "recommended_score": best_score,
        "wrist_step_deg": args.step, "wrist_free_fraction": float(space.free.mean()),
        "wrist_window_deg": args.window, "wrist_rectangle": wrist,
    }
    if args.out:
        from robot.motion.workspace_plots import plot_workspace

        report["plots"] = [str(p) for p in plot_workspace(Path(args.out), space, everywhere, rect,
                                                           envelope, best_envelope, budget)]
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    print(f"head envelope around the neutral pose {np.round(report['neutral_deg'], 1).tolist()} deg "
          "(m for x, y, z; deg for roll, pitch, yaw)")
    print(f"  {'axis':6} {'minus':>8} {'plus':>8} {'budget':>8}   recommended: {'minus':>8} {'plus':>8}")
    for k, axis in enumerate(AXES):
        b = budget[k] if k < 3 else deg(budget[k])
        e, r = report["envelope"][axis], report["recommended_envelope"][axis]
        print(f"  {axis:6} {e['minus']:8.3f} {e['plus']:8.3f} {b:8.3f}                {r['minus']:8.3f} "
              f"{r['plus']:8.3f}")
    print(f"  score {report['score']:.2f} (smallest reach over budget); recommended neutral "
          f"{np.round(report['recommended_neutral_deg'], 1).tolist()} deg, score {best_score:.2f}")
    where = f"q2/q3 within {args.window:g} deg of neutral, step {args.step:g} deg"
    if wrist:
        print(f"wrist ranges free of collision for every {where}: "
              f"q4 {wrist['q4_deg']} deg, q5 {wrist['q5_deg']} deg")
    else:
        print(f"no q4/q5 range is free of collision for every {where}")
    for path in report.get("plots", []):
        print(f"  plot {path}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="robocue", description="Motion pipeline for a robot-based flight "
                     "simulator: JSBSim flights, motion cueing, robot motion.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser,
                                metavar="COMMAND")

    p = sub.add_parser("scenarios", help="list the shipped scenarios",
                       description="List the shipped scenarios, one line each.")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=_cmd_scenarios)

    p = sub.add_parser("aircraft", help="list the supported aircraft",
                       description="List the supported aircraft.")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=_cmd_aircraft)

    p = sub.add_parser("fly", help="fly a scenario with JSBSim and record it",
                       description="Fly a scenario (a shipped name or a TOML file) with JSBSim "
                       f"at {FRAME_RATE} Hz and record every frame in a run database.")
    p.add_argument("scenario", help="shipped scenario name (see 'robocue scenarios') or a .toml file")
    p.add_argument("--aircraft", metavar="NAME", help="fly another supported aircraft")
    p.add_argument("--out", metavar="RUN.db",
                   help="run database (default: SCENARIO.db here; an existing one gets a new run)")
    p.add_argument("--realtime", action="store_true", help="hold 60 Hz of wall time")
    p.add_argument("--duration", type=_positive_seconds, metavar="S",
                   help="stop after S seconds of flight (default: fly every phase)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--publish", action="store_true",
                   help="publish every frame's aircraft state on Zenoh (for robocue motion)")
    p.add_argument("--link", metavar="FILE", help="link configuration of --publish")
    p.set_defaults(func=_cmd_fly)

    p = sub.add_parser("cue", help="run a motion-cueing algorithm over a recording",
                       description="Run a washout filter over a recorded run (RUN.db, the latest "
                       "run) or a CSV in the documented layout; write the cue series as CSV and "
                       "the metrics as JSON.")
    p.add_argument("input", metavar="INPUT", help="run database (.db) or aircraft CSV (.csv)")
    p.add_argument("--algo", choices=("classical", "optimal", "ga"), default="optimal",
                   help="cueing algorithm (default: optimal; ga needs --filter)")
    p.add_argument("--filter", metavar="FILTER.toml", help="the filter file of --algo ga")
    p.add_argument("--config", metavar="FILE", help="cueing configuration overriding the defaults")
    p.add_argument("--out", metavar="OUT.csv",
                   help="cue series (default: INPUT-ALGO-cues.csv; metrics beside it as .metrics.json)")
    p.add_argument("--plot", metavar="DIR", help="write one PNG figure per channel into DIR")
    p.add_argument("--json", action="store_true", help="print the metrics as JSON")
    p.set_defaults(func=_cmd_cue)

    p = sub.add_parser("run", help="fly a scenario through the whole chain to the mock controller",
                       description="Fly a scenario with JSBSim through cueing, robot motion, "
                       "Zenoh, the EGM bridge and the mock controller (both started as their own "
                       "processes on loopback); record everything in a run database, print a "
                       "summary and write an HTML report. Offline (the default) the controller "
                       "runs on simulated time in lockstep; --realtime holds 60 Hz and 4 ms.")
    p.add_argument("scenario", help="shipped scenario name or a .toml file")
    p.add_argument("--algo", choices=("classical", "optimal", "ga"), default="optimal")
    p.add_argument("--filter", metavar="FILTER.toml", help="the filter file of --algo ga")
    p.add_argument("--realtime", action="store_true", help="60 Hz and the controller's 4 ms clock")
    p.add_argument("--out", metavar="RUN.db", help="run database (default: SCENARIO.db here)")
    p.add_argument("--report", metavar="REPORT.html", help="report file (default: beside the database)")
    p.add_argument("--config", metavar="FILE", help="cueing configuration")
    p.add_argument("--cell", metavar="FILE", help="cell description (default: the shipped cell)")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("tune", help="tune the optimal washout with the genetic algorithm",
                       description="Tune the LQR optimal washout's transfer functions with the "
                       "thesis's genetic algorithm on one or more recordings (run databases or "
                       "aircraft CSVs) and write the filter file that 'robocue cue --algo ga "
                       "--filter' runs.")
    p.add_argument("inputs", nargs="+", metavar="INPUT", help="run database (.db) or aircraft CSV")
    p.add_argument("--out", required=True, metavar="FILTER.toml", help="filter file to write")
    p.add_argument("--generations", type=_positive_int, metavar="N", help="generation limit")
    p.add_argument("--seed", type=int, metavar="S", help="random seed (same seed, same result)")
    p.add_argument("--config", metavar="FILE", help="tuning configuration (GA and objective weights)")
    p.add_argument("--cueing", metavar="FILE", help="cueing configuration (scaling, LQR weights)")
    p.add_argument("--filter", metavar="FILTER.toml", help="start from this filter file, not the LQR design")
    p.add_argument("--holdout", metavar="INPUT", help="an input kept out of the tuning, for the report")
    p.add_argument("--report", metavar="DIR", help="write the comparison figures and tables into DIR")
    p.set_defaults(func=_cmd_tune)

    robot = sub.add_parser("robot", help="robot kinematics for people and scripts",
                           description="Forward and inverse kinematics of the cell's robot.")
    robot_sub = robot.add_subparsers(dest="robot_command", required=True, parser_class=_Parser,
                                     metavar="COMMAND")
    p = robot_sub.add_parser("fk", help="pose of a frame for six joint angles",
                             description="Print the pose of the flange (or another frame) for "
                             "joint angles in degrees, as JSON: position in mm, quaternion, "
                             "ZYX Euler angles in degrees.")
    p.add_argument("joints", nargs=6, type=_finite, metavar="Q", help="joint angles q1..q6 [deg]")
    p.add_argument("--track", type=_finite, metavar="MM", help="carriage position (default: neutral)")
    p.add_argument("--frame", choices=("flange", "cabin", "head"), default="flange")
    p.add_argument("--cell", metavar="FILE", help="cell description (default: the shipped cell)")
    p.set_defaults(func=_cmd_robot_fk)
    p = robot_sub.add_parser("ik", help="joint angles for a pose",
                             description="Print the axis positions that put the head (or the "
                             "flange) at a pose: X Y Z in mm in the cell frame, ROLL PITCH YAW "
                             "in degrees (ZYX).")
    p.add_argument("pose", nargs=6, type=_finite, metavar="V", help="X Y Z [mm] ROLL PITCH YAW [deg]")
    p.add_argument("--frame", choices=("flange", "head"), default="head")
    p.add_argument("--track", type=_finite, metavar="MM", help="hold the carriage at MM")
    p.add_argument("--cell", metavar="FILE", help="cell description (default: the shipped cell)")
    p.set_defaults(func=_cmd_robot_ik)

    p = sub.add_parser("workspace", help="workspace of the cell: wrist space, head envelope",
                       description="Compute the collision-free q4/q5 space over q2/q3, the "
                       "largest q4/q5 rectangle free for every q2/q3, the reachable head envelope "
                       "around the neutral pose and the neutral pose that maximises it.")
    p.add_argument("--step", type=_in_range(0, 90, "deg", open_lo=True), default=10.0,
                   metavar="DEG", help="grid step of the wrist space (default 10)")
    p.add_argument("--window", type=_in_range(0, 180, "deg"), default=20.0, metavar="DEG",
                   help="q2/q3 around neutral over which a wrist range must be free (default 20)")
    p.add_argument("--out", metavar="DIR", help="write PNG plots into DIR")
    p.add_argument("--cell", metavar="FILE", help="cell description (default: the shipped cell)")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.set_defaults(func=_cmd_workspace)

    from pipeline.cli.link import add_commands

    add_commands(sub, _positive_seconds, _finite)

    p = sub.add_parser("export", help="export a recorded run as CSV",
                       description="Write the samples of a recorded run as CSV in the layout "
                       "documented in the README.")
    p.add_argument("database", metavar="RUN.db")
    p.add_argument("--csv", required=True, metavar="OUT.csv", help="CSV file to write")
    p.add_argument("--run", type=int, metavar="ID", help="run id (default: the latest)")
    p.set_defaults(func=_cmd_export)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    # Signal handlers belong to the main thread (main() called from another is left as is).
    handles_sigterm = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _terminate) if handles_sigterm else None
    try:
        return args.func(args)
    except RunError as exc:
        print(f"robocue: error: {exc}", file=sys.stderr)
        return EXIT_RUN_FAILED
    except (FlightDiverged, ScenarioTimeout) as exc:
        print(f"robocue: error: {exc} (the recording up to that point is kept)", file=sys.stderr)
        return EXIT_RUN_FAILED
    except UnreachablePose as exc:
        print(f"robocue: error: {exc}", file=sys.stderr)
        return EXIT_RUN_FAILED
    except (AircraftError, RecordingError, PipelineError, RobotError) as exc:
        print(f"robocue: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except Terminated:
        print("robocue: terminated", file=sys.stderr)
        return EXIT_TERMINATED
    except KeyboardInterrupt:
        print("robocue: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        if handles_sigterm:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())
