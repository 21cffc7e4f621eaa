"""Trade-off curves of the cueing configuration: for each point (the shipped configuration,
then each ``--point``), the OMCT at 1 rad/s of the five channels the fidelity classes judge
and of heave, on the cue and delivered through the robot, beside the perception counts the
points trade against: the coordinated turn's roll-in (the simulator pilot's peak sensed roll
against the threshold while the aircraft pilot's is above it) and its false lateral cues,
and the reversals and false cues, delivered, on each scenario of ``--scenarios``.

    .venv/bin/python tools/tradeoff.py [--algo optimal|classical|ga [--filter F]] \\
        [--point "optimal.sway-roll.rotation_q_scale=30"] \\
        [--point "optimal.sway-roll.rotation_q_scale=30; scaling.y.s0=1.0"] \\
        [--scenarios manoeuvre-turn-30,lrop-08r-circuit] [--json]

A point is a list of ``table.key=value`` assignments separated by ``;``, layered over the
shipped cueing file as a user's ``--cueing`` file would be (values in TOML syntax). Each
scenario is flown once by JSBSim; every point re-cues the same samples.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import tomllib
from pathlib import Path

import numpy as np
import tomli_w

from aircraft.motion_axes import MOTION_AXES
from pipeline.chain.algorithms import make_cueing
from pipeline.chain.motion_chain import MotionChain
from pipeline.cueing.config import load_config
from pipeline.cueing.stage import CueSeries
from pipeline.cueing.washouts.ga import load_tuned_filters
from pipeline.errors import CueingConfigError
from pipeline.evaluate.batch import FlightSource, fly_flight
from pipeline.evaluate.omct import run_omct
from pipeline.run.delivered import commanded_motion, delivered_motion, sensed_motion
from robot.cell import load_cell
from robot.model.kinematics import RobotModel
from robot.motion.stage import RobotMotionStage

OMCT_TESTS = ("surge", "sway", "heave", "roll", "pitch", "yaw")
TURN = "manoeuvre-turn-30"


def _overrides(point: str) -> dict:
    """The nested table of a point's assignments."""
    root: dict = {}
    for assignment in filter(None, (a.strip() for a in point.split(";"))):
        key, _, value = assignment.partition("=")
        *tables, name = key.strip().split(".")
        node = root
        for table in tables:
            node = node.setdefault(table, {})
        node[name] = tomllib.loads(f"v = {value.strip()}")["v"]
    return root


def _config(point: str, folder: Path):
    if not point:
        return load_config()
    path = folder / f"point-{abs(hash(point))}.toml"
    path.write_text(tomli_w.dumps(_overrides(point)))
    return load_config(path)


def _turn_figures(series: CueSeries, delivered_sensed: np.ndarray, thresholds) -> dict:
    """The roll-in: peak sensed roll of the simulator pilot over the threshold where the
    aircraft pilot's is above it (felt: above 1)."""
    roll = MOTION_AXES.index("roll")
    felt = np.abs(series.sensed_aircraft[:, roll]) > thresholds[roll]
    peak = float(np.abs(delivered_sensed[felt]).max() / thresholds[roll]) if felt.any() else 0.0
    return {"roll_in_peak_over_threshold": peak}


def _scenario_figures(samples, algo: str, config, model: RobotModel, filters=None) -> dict:
    chain = MotionChain(make_cueing(algo, config, model, filters=filters), RobotMotionStage(model))
    frames = [chain.step(s) for s in samples]
    series = CueSeries.of([f.cue for f in frames], chain.cueing.events)
    motion = commanded_motion(model, [f.motion.command for f in frames])
    delivered = delivered_motion(motion, series, config)
    figures = {axis: {"false": c.false_cues, "false_s": c.false_cue_s, "reversed": c.reversals,
                      "reversed_s": c.reversed_cue_s, "missed": c.missing_cues}
               for axis, c in delivered.channels.items()}
    # The delivered sensed roll at the frames, for the turn's roll-in.
    sensed = sensed_motion(motion, config)
    roll = np.interp(series.t, motion.t, sensed[:, MOTION_AXES.index("roll")])
    return {"channels": figures,
            **_turn_figures(series, roll, config.vestibular.thresholds),
            "robot_events": len(chain.robot.events)}


def _flown(name: str) -> list:
    """The samples of a shipped scenario, flown with JSBSim."""
    return list(fly_flight(FlightSource("scenario", name))[0])


def measure(point: str, algo: str, flights: dict, model: RobotModel, folder: Path,
            filters=None) -> dict:
    config = _config(point, folder)
    omct = run_omct(algo, lambda: make_cueing(algo, config, model, filters=filters), model, OMCT_TESTS,
                    (1.0,))
    rows = {}
    for name in OMCT_TESTS:
        p = omct.at(name)
        rows[name] = {"cue": [p.cue.gain, p.cue.phase_deg, p.cue.fidelity],
                      "delivered": [p.delivered.gain, p.delivered.phase_deg,
                                    p.delivered.fidelity]}
    scenarios = {name: _scenario_figures(samples, algo, config, model, filters)
                 for name, samples in flights.items()}
    return {"point": point or "shipped", "omct_1_rad_s": rows, "scenarios": scenarios}


def _listed(channels: dict, kind: str) -> str:
    return " ".join(f"{a}:{v[kind]} ({v[kind + '_s']:.2f} s)" for a, v in channels.items()
                    if v[kind]) or "none"


def _print(row: dict) -> None:
    print(f"== {row['point']}")
    print("  OMCT 1 rad/s delivered (cue):  " + "  ".join(
        f"{name} {r['delivered'][0]:.2f}/{r['delivered'][1]:+.0f}° {r['delivered'][2]}"
        f" ({r['cue'][0]:.2f}/{r['cue'][1]:+.0f}°)" for name, r in row["omct_1_rad_s"].items()))
    for name, s in row["scenarios"].items():
        c = s["channels"]

        print(f"  {name}: false cues {_listed(c, 'false')}; reversals {_listed(c, 'reversed')}; "
              f"roll-in peak {s['roll_in_peak_over_threshold']:.2f}× threshold; "
              f"robot events {s['robot_events']}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--algo", default="optimal")
    parser.add_argument("--filter", type=Path, help="the filter file of --algo ga")
    parser.add_argument("--point", action="append", default=[])
    parser.add_argument("--scenarios", default=f"{TURN},lrop-08r-circuit")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    if args.algo == "ga" and args.filter is None:
        parser.error("--algo ga needs --filter FILTER.toml")
    filters = load_tuned_filters(args.filter) if args.filter is not None else None
    model = RobotModel(load_cell())
    flights = {name: _flown(name) for name in args.scenarios.split(",")}
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        for point in ["", *args.point]:
            try:
                row = measure(point, args.algo, flights, model, Path(folder), filters)
            except CueingConfigError as exc:
                print(f"== {point}: not a cueing configuration: {exc}", file=sys.stderr)
                continue
            rows.append(row)
            if not args.json:
                _print(row)
                sys.stdout.flush()
    if args.json:
        print(json.dumps(rows, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
