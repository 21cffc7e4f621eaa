"""The whole-chain commands: ``robocue run`` (a scenario through the chain to the controller)
and ``robocue live`` (flown live, pilot in the loop)."""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
from pathlib import Path

from aircraft.output_path import check_outputs
from aircraft.recording import check_run_database
from aircraft.scenario import load_scenario
from pipeline.chain.algorithms import MPC
from pipeline.cli.link import stop_on_signals
from pipeline.cli.options import (
    add_algorithm,
    add_cell,
    add_cueing,
    add_flightgear,
    add_known_future,
    add_link,
    cueing_config,
    default_database,
    known_future,
    link_file,
    positive_seconds,
    tuned_filters,
)
from pipeline.cli.progress import ProgressBar
from pipeline.cli.view import add_view, follower, open_live
from pipeline.errors import RunError
from robot.model.neutral_check import load_checked_cell


def _cmd_run(args: argparse.Namespace) -> int:
    from pipeline.run.report import write_run_report
    from pipeline.run.scenario_run import run

    filters = tuned_filters(args)
    link = link_file(args)
    config = cueing_config(args)
    cell = load_checked_cell(args.cell)
    scenario = load_scenario(args.scenario)
    out = Path(args.out) if args.out else default_database(args.scenario)
    report_path = Path(args.report) if args.report else out.with_suffix(".html")
    # Before the run, not after it: a report that cannot be written would lose the run's end.
    check_outputs([args.scenario, args.cueing, args.filter, args.cell, args.link],
                  files=[out, report_path])
    check_run_database(out)
    future = known_future(args)
    with contextlib.ExitStack() as stack:
        on_frame = None
        if args.view:
            on_frame = follower(stack.enter_context(open_live(args, cell,
                                                              f"run: {scenario.name}")))
        bar = stack.enter_context(contextlib.closing(
            ProgressBar(scenario.nominal_duration, "run")))
        outcome = run(args.scenario, config, cell, out, args.algo, filters, args.realtime,
                      lambda t, played=None: bar.update(*_progress(t, played)), link_file=link,
                      known_future=future, on_frame=on_frame)
    comparison = None
    if args.compare:
        from pipeline.chain.algorithms import LABELS
        from pipeline.evaluate.comparison import compare
        from robot.model.kinematics import RobotModel

        print("comparing the cueing algorithms on the flight ...", flush=True)
        comparison = compare([f.sample for f in outcome.frames], LABELS, config,
                             RobotModel(cell), filters, scenario.judged_on)
    report = write_run_report(report_path, outcome, cell, comparison)
    s = outcome.summary
    print(f"{s.scenario}: {s.frames} frames ({s.duration_s:.1f} s) through the whole chain "
          f"-> {out} (run {s.run_id})")
    print("  sensed correlation   " + ", ".join(f"{a} {c.perceived_correlation:.2f}"
                                               for a, c in s.fidelity.items()))
    print(f"  total sensed error   {s.total_perceived_rms_error:.3f} (threshold units)")
    print("  false/missed/reversed " + ", ".join(
        f"{a} {c.false_cues}/{c.missing_cues}/{c.reversals}" for a, c in s.fidelity.items())
          + " episodes (" + ", ".join(f"{c.false_cue_s + c.missing_cue_s + c.reversed_cue_s:.1f}"
                                      for c in s.fidelity.values()) + " s)")
    d = s.delivered
    print("  delivered vs cue     " + (d.against_cue() if d is not None else
                                       "nothing measured: the controller reported too little")
          + " (the controller's feedback)")
    print("  setpoints vs cue     " + s.setpoints.against_cue())
    if d is not None:
        print("  delivered vs aircraft false/missed/reversed " + ", ".join(
            f"{a} {c.false_cues}/{c.missing_cues}/{c.reversals}" for a, c in d.channels.items()))
    print(f"  following            {s.following.describe()}")
    budget = ("the MPC keeps the axes' ranges, not the washout's Cartesian budget"
              if s.algorithm.startswith(MPC) else
              "inside budget " + ("yes" if s.workspace.inside_budget else "NO"))
    print("  peak displacement    " + ", ".join(f"{v:.3f}" for v in s.workspace.peak_displacement_m)
          + f" m; {budget}")
    print(f"  range used (peak)    {s.closest_to_a_limit.describe_use()}")
    print(f"  closest to a limit   axis {s.closest_to_a_limit.axis} at "
          f"{s.closest_to_a_limit.fraction_of_range * 100:.1f} % of its range; "
          f"limit violations {s.limit_violations}")
    print(f"  closest to obstacle  {s.closest_to_an_obstacle_m:.3f} m; "
          f"setpoints inside the margin {s.inside_collision_margin}")
    print(f"  controller           {s.controller.faults} faults, "
          f"{s.controller.missed_replies} cycles without a reply of {s.controller.cycles}"
          + (f"; {s.controller.stopped}" if s.controller.stopped else ""))
    print(f"  bridge               {s.bridge.describe()}")
    print("  cost per frame p99   " + ", ".join(f"{name.replace('_', ' ')} {v.p99_us:.0f} us"
                                               for name, v in s.stage_latency.items()))
    for r in comparison or ():
        ratio = "" if r.ratio_to_optimal is None else f" ({r.ratio_to_optimal:.2f} of optimal)"
        print(f"  compared {r.algorithm:11} delivered total sensed error "
              f"{r.total_sensed_error:.3f}{ratio}, reversals {sum(r.reversals.values())}, "
              f"limit violations {r.limit_violations}, inside margin {r.inside_collision_margin}")
    print(f"  report               {report}")
    if outcome.failures:  # the summary and the report are out: the reason, on one line
        raise RunError(f"run {s.run_id} failed: {s.failure} (recorded in {out}, report "
                       f"{report})")
    return 0


def _cmd_live(args: argparse.Namespace) -> int:
    from aircraft.catalog import aircraft_profile
    from aircraft.runway import runway
    from pipeline.chain.algorithms import make_cueing
    from pipeline.chain.motion_chain import MotionChain
    from pipeline.live.flight import live
    from pipeline.run.directory import run_directory
    from robot.model.kinematics import RobotModel
    from robot.motion.stage import RobotMotionStage

    filters = tuned_filters(args)
    link = link_file(args)
    cell = load_checked_cell(args.cell)
    profile = aircraft_profile(args.aircraft)
    out = Path(args.out) if args.out else None
    check_outputs([args.cueing, args.filter, args.cell, args.link],
                  files=[out] if out is not None else [])
    if out is not None:
        check_run_database(out)
    model = RobotModel(cell)
    chain = MotionChain(make_cueing(args.algo, cueing_config(args), model, filters=filters,
                                    realtime=True),
                        RobotMotionStage(model))
    runway(f"{args.airport}/{args.runway}")  # an unknown one refused before anything starts
    source = None
    if args.controls != "zenoh":  # no pygame: refused before anything starts
        from pipeline.live.control_sources import PygameControls

        source = PygameControls(profile.engines)
    with contextlib.ExitStack() as stack:
        sinks = []
        if args.flightgear:
            from aircraft.flightgear import FlightGearOutput

            visuals = stack.enter_context(FlightGearOutput(args.flightgear, profile.engines))
            flown = [None]  # the last controls flown: paused frames keep the surfaces there

            def to_flightgear(frame) -> None:
                flown[0] = frame.controls or flown[0]
                visuals.send(frame.chain.sample, flown[0])

            sinks.append(to_flightgear)
        if args.view:
            title = f"live: {args.aircraft} on {args.airport}/{args.runway}"
            sinks.append(follower(stack.enter_context(open_live(args, cell, title))))
        recording = None
        if out is not None:
            from pipeline.live.recording import LiveRecording

            recording = stack.enter_context(LiveRecording(out))
        stop = stop_on_signals()
        print(f"live: {args.aircraft} on {args.airport}/{args.runway}, controls from "
              f"{args.controls}; pause, resume and reset from the controls"
              + (f"; recording into {out}" if out is not None else ""), flush=True)

        def on_frame(frame) -> None:
            for sink in sinks:
                sink(frame)

        from pipeline.chain.motion_chain import observer_events

        on_frame.events = lambda: [e for sink in sinks for e in observer_events(sink)]

        directory = stack.enter_context(run_directory("robocue-live-"))
        outcome = live(chain, args.aircraft, f"{args.airport}/{args.runway}", args.seconds,
                       directory, stop, source, on_frame=on_frame if sinks else None,
                       link_file=link, recording=recording)
    result = dict(outcome.__dict__)
    if recording is not None:
        result |= {"database": str(out), "run_id": recording.run_id}
    print(json.dumps(result), flush=True)
    failure = live_failure(outcome)
    if failure:
        print(f"robocue live: failed: {failure}", file=sys.stderr, flush=True)
        return 1
    return 0


def live_failure(outcome) -> str:
    """Why a live flight failed (empty when it did not): the controller faulted, or the
    flight ended held after a divergence of the flight model that was never reset."""
    reasons = []
    if outcome.controller_faults < 0:
        reasons.append("no status ever came from the controller")
    elif outcome.controller_faults:
        reasons.append(f"the controller faulted {outcome.controller_faults} time(s) "
                       f"(bridge {outcome.bridge_state})")
    if outcome.diverged:
        reasons.append("the flight model diverged and the flight ended held, never reset")
    return "; ".join(reasons)


def _progress(t: float, played: float | None) -> tuple[float, str]:
    """The run's progress bar: how far the controller has played (offline, where it plays
    behind the flight and the run ends when it has played all) or the flight's time."""
    if played is None:
        return t, f"t = {t:.0f} s"
    return played, f"flown to {t:.0f} s, played to {played:.0f} s"


def register(sub) -> None:
    """Adds this family's commands to the ``robocue`` parser's subcommands."""
    p = sub.add_parser("run", help="fly a scenario through the whole chain to the mock controller",
                       description="Fly a scenario with JSBSim through cueing, robot motion, "
                       "Zenoh, the EGM bridge and the mock controller (both started as their own "
                       "processes on loopback); record everything in a run database, print a "
                       "summary and write an HTML report. Offline (the default) the controller "
                       "runs on simulated time in lockstep; --realtime holds 60 Hz and 4 ms.")
    p.add_argument("scenario", help="shipped scenario name or a .toml file")
    add_algorithm(p)
    p.add_argument("--realtime", action="store_true", help="60 Hz and the controller's 4 ms clock")
    add_known_future(p)
    p.add_argument("--compare", action="store_true",
                   help="after the run, compare classical, optimal, ga (--filter, else the "
                   "untuned LQR), mpc and mpc on the known future on its flight, in one "
                   "process, and put the table in the report")
    p.add_argument("--out", metavar="RUN.db", help="run database (default: SCENARIO.db here)")
    p.add_argument("--report", metavar="REPORT.html", help="report file (default: beside the database)")
    add_view(p)
    add_cueing(p, former="--config")
    add_cell(p)
    add_link(p, loopback=True)
    p.set_defaults(func=_cmd_run)
    p = sub.add_parser("live", help="fly live, pilot in the loop, through the whole chain",
                       description="Fly in real time at 60 Hz with the pilot's controls from "
                       "Zenoh (pilot/controls), a joystick or the keyboard (pygame), through "
                       "cueing, robot motion, the EGM bridge and the mock controller.")
    p.add_argument("--aircraft", default="c172p",
                   help="the aircraft flown (robocue aircraft lists them; default c172p)")
    p.add_argument("--airport", default="LROP", help="the airport's ICAO code (default LROP)")
    p.add_argument("--runway", default="08R", help="the runway the flight starts on, at its "
                   "threshold (default 08R)")
    p.add_argument("--controls", choices=("zenoh", "joystick", "keyboard"), default="zenoh",
                   help="where the pilot's controls come from: pilot/controls on Zenoh (any "
                   "cockpit hardware), a joystick or the keyboard (the live extra; default "
                   "zenoh)")
    add_algorithm(p)
    p.add_argument("--seconds", type=positive_seconds, metavar="S", help="stop after S seconds")
    p.add_argument("--out", metavar="RUN.db", help="record the flight into this run database "
                   "(the tables robocue run writes; an existing one gets a new run)")
    add_flightgear(p)
    add_view(p)
    add_cueing(p)
    add_cell(p)
    add_link(p, loopback=True)
    p.set_defaults(func=_cmd_live)
