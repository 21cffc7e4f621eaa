"""The flight commands: ``robocue scenarios``, ``aircraft``, ``fly`` and ``export``."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from aircraft.catalog import aircraft_profile, supported_aircraft
from aircraft.csv_layout import write_csv
from aircraft.errors import AircraftError, OutputError
from aircraft.flight import fly
from aircraft.flight_model import FRAME_RATE
from aircraft.output_path import check_outputs
from aircraft.recording import RunRecorder, check_run_database, read_run
from aircraft.scenario import load_scenario, shipped_scenarios
from aircraft.summary import summarise
from pipeline.cli.options import add_flightgear, add_link, default_database, positive_seconds
from pipeline.cli.progress import ProgressBar


def _cmd_scenarios(args: argparse.Namespace) -> int:
    rows = []
    for name in shipped_scenarios():
        scenario = load_scenario(name)
        rows.append({"name": name, "aircraft": scenario.aircraft,
                     "nominal_duration_s": scenario.nominal_duration,
                     "description": scenario.description,
                     "judged_on": list(scenario.judged_on)})
    if args.json:
        print(json.dumps(rows, indent=2))
    else:
        width = max(len(r["name"]) for r in rows)
        for r in rows:
            judged = f" (judged on {', '.join(r['judged_on'])})" if r["judged_on"] else ""
            print(f"{r['name']:<{width}}  {r['aircraft']:<6} {r['nominal_duration_s']:5.0f} s  "
                  f"{r['description']}{judged}")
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


def _cmd_fly(args: argparse.Namespace) -> int:
    if args.flightgear and not args.realtime:
        raise OutputError("--flightgear needs --realtime (the visuals follow the wall clock)")
    scenario = load_scenario(args.scenario)
    if args.aircraft is not None:
        scenario = scenario.with_aircraft(args.aircraft)
    out = Path(args.out) if args.out else default_database(args.scenario)
    check_outputs([args.scenario, args.link], files=[out])
    check_run_database(out)
    created = not out.exists()
    expected = min(scenario.nominal_duration, args.duration or math.inf)
    progress = ProgressBar(expected, scenario.name,
                           enabled=False if args.realtime or args.json else None)
    sinks, publishing, visuals = [lambda s, phase: progress.update(s.t, phase)], None, None
    if args.flightgear:
        from aircraft.flightgear import FlightGearOutput

        visuals = FlightGearOutput(args.flightgear, aircraft_profile(scenario.aircraft).engines)
        sinks.append(lambda s, _phase: visuals.send(s))
    if args.publish:
        from pipeline.chain.aircraft_publisher import AircraftPublisher

        publishing = AircraftPublisher(Path(args.link) if args.link else None)
        publishing.wait_for_subscriber()
        sinks[0] = publishing.frame

    def on_frame(s, phase) -> None:
        for sink in sinks:
            sink(s, phase)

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
            if visuals is not None:
                visuals.close()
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
            "flightgear_datagrams": None if visuals is None else visuals.sent,
        }, indent=2))
        return 0
    print(f"{scenario.name}: {scenario.aircraft}, recorded as run {result.run_id} in {out}")
    for line in summary.lines(scenario.runway):
        print(f"  {line}")
    if args.realtime:
        mean = pacing.wall / max(pacing.frames - 1, 1)
        print(f"  real time        mean frame {mean * 1000:.3f} ms, {pacing.late} late frames"
              + (f" (worst late by {pacing.worst_late * 1000:.1f} ms)" if pacing.late else ""))
        if visuals is not None:
            host, port = args.flightgear
            print(f"  flightgear       {visuals.sent} datagrams to {host}:{port}"
                  + (f", {visuals.failed} not sent" if visuals.failed else ""))
    else:
        speed = summary.duration / pacing.wall if pacing.wall > 0 else math.inf
        print(f"  wall time        {pacing.wall:.2f} s ({speed:.0f}x real time)")
    return 0


def _cmd_export(args: argparse.Namespace) -> int:
    check_outputs([args.database], files=[args.csv])
    info, samples = read_run(Path(args.database), args.run)
    rows = write_csv(samples, Path(args.csv))
    print(f"run {info.id} ({info.scenario}, {info.status}): {rows} rows written to {args.csv}")
    return 0


def register(sub) -> None:
    """Adds this family's commands to the ``robocue`` parser's subcommands."""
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
    p.add_argument("--duration", type=positive_seconds, metavar="S",
                   help="stop after S seconds of flight (default: fly every phase)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--publish", action="store_true",
                   help="publish every frame's aircraft state on Zenoh (for robocue motion)")
    add_flightgear(p)
    add_link(p)
    p.set_defaults(func=_cmd_fly)
    p = sub.add_parser("export", help="export a recorded run as CSV",
                       description="Write the samples of a recorded run as CSV in the layout "
                       "of the documentation's reference (docs/reference/recordings.md).")
    p.add_argument("database", metavar="RUN.db")
    p.add_argument("--csv", required=True, metavar="OUT.csv", help="CSV file to write")
    p.add_argument("--run", type=int, metavar="ID", help="run id (default: the latest)")
    p.set_defaults(func=_cmd_export)
