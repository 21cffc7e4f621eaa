"""The fidelity commands: ``robocue omct`` (the Objective Motion Cueing Test of an
algorithm, on the cue and on what the robot delivers)."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from aircraft.output_path import check_outputs
from pipeline.cli.options import add_algorithm, add_cell, add_cueing, cueing_config, tuned_filters
from pipeline.cli.progress import ProgressBar


def _names(text: str, known: tuple[str, ...], what: str) -> tuple[str, ...]:
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    unknown = [n for n in names if n not in known]
    if unknown or not names:
        raise argparse.ArgumentTypeError(f"unknown {what} '{','.join(unknown) or text}' "
                                         f"(one or more of {', '.join(known)})")
    return names


def _tests(text: str) -> tuple[str, ...]:
    from pipeline.cueing.omct import TEST_NAMES

    return _names(text, TEST_NAMES, "test")


def _frequencies(text: str) -> tuple[float, ...]:
    from pipeline.cueing.omct import FREQUENCIES

    return tuple(float(v) for v in _names(text, tuple(f"{f:g}" for f in FREQUENCIES),
                                          "frequency"))


def _cmd_omct(args: argparse.Namespace) -> int:
    from pipeline.chain.algorithms import MPC, describe, make_cueing
    from pipeline.cueing.omct import BOUNDARIES, DIRECT
    from pipeline.evaluate.omct import run_omct
    from robot.model.kinematics import RobotModel
    from robot.model.neutral_check import load_checked_cell

    filters = tuned_filters(args)
    check_outputs([args.cueing, args.filter, args.cell], dirs=[args.out])
    config = cueing_config(args)
    robot = (RobotModel(load_checked_cell(args.cell))
             if args.algo == MPC or not args.no_delivered else None)
    model = None if args.no_delivered else robot
    total = len(args.tests) * len(args.frequencies)
    bar = ProgressBar(total, f"omct {args.algo}", unit="points",
                      enabled=False if args.json else None)
    done = [0]

    def progress(test: str, omega: float) -> None:
        done[0] += 1
        bar.update(done[0], f"{test} {omega:g} rad/s")

    try:
        result = run_omct(args.algo, lambda: make_cueing(args.algo, config, robot, filters=filters),
                          model, args.tests, args.frequencies, progress)
    finally:
        bar.close()
    plain = result.to_json()
    if args.out:
        from pipeline.evaluate.omct_plots import plot_bode

        out = Path(args.out)
        plain["figures"] = [str(p) for p in plot_bode(result, out)]
        (out / f"omct-{args.algo}.json").write_text(json.dumps(plain, indent=2))
    if args.json:
        print(json.dumps(plain, indent=2))
        return 0
    amplitudes = result.amplitudes
    print(f"OMCT, {describe(args.algo)}: inputs of {amplitudes['translation']:g} m/s² and "
          f"{math.degrees(amplitudes['rotation']):g} deg/s; gain and phase [deg] of the "
          "simulator pilot against the aircraft pilot" + ("" if model is None else
                                                          ", on the cue and delivered by the robot"))
    for name, points in result.tests.items():
        print(f"  {name}")
        header = f"    {'rad/s':>7} {'cue gain':>9} {'phase':>7}"
        if model is not None:
            header += f" {'delivered':>10} {'phase':>7}"
        print(header)
        for p in points:
            line = f"    {p.omega:7.3f} {p.cue.gain:9.3f} {p.cue.phase_deg:7.1f}"
            if p.delivered is not None:
                line += f" {p.delivered.gain:10.3f} {p.delivered.phase_deg:7.1f}"
            print(line + ("  *" if p.tilt_limited else ""))
    if any(p.tilt_limited for points in result.tests.values() for p in points):
        print("  * the tilt coordinator's rate or acceleration limit bound during the fit: the "
              "point measures the limiter as much as the washout")
    at_one = [n for n in result.tests if n in DIRECT and 1.0 in args.frequencies]
    if at_one:
        print(f"fidelity at 1 rad/s ({BOUNDARIES})")
        for name in at_one:
            p = result.at(name)
            line = f"  {name:6} cue {p.cue.fidelity}"
            if p.delivered is not None:
                line += f", delivered {p.delivered.fidelity}"
            print(line)
    for path in plain.get("figures", []):
        print(f"  figure {path}")
    return 0


def register(sub) -> None:
    """Adds this family's commands to the ``robocue`` parser's subcommands."""
    from pipeline.cueing.omct import FREQUENCIES, TEST_NAMES

    p = sub.add_parser("omct", help="the Objective Motion Cueing Test of an algorithm",
                       description="Sinusoidal aircraft inputs at the twelve OMCT frequencies "
                       "(ICAO 9625): gain and phase of the simulator pilot's response in ten "
                       "tests (roll, pitch, yaw, surge, sway, heave and four cross-couplings), "
                       "on the cueing stage's output and on the head motion the robot delivers "
                       "(forward kinematics of the commanded setpoints), with the fidelity "
                       "class at 1 rad/s.")
    add_algorithm(p)
    add_cueing(p)
    add_cell(p)
    p.add_argument("--tests", type=_tests, default=TEST_NAMES, metavar="T,T",
                   help="tests to run (default all: " + ", ".join(TEST_NAMES) + ")")
    p.add_argument("--frequencies", type=_frequencies, default=FREQUENCIES, metavar="W,W",
                   help="frequencies [rad/s] among the twelve (default all)")
    p.add_argument("--no-delivered", action="store_true",
                   help="measure the cue only (the robot stage left out: much faster)")
    p.add_argument("--out", metavar="DIR", help="write the JSON and one Bode figure per test")
    p.add_argument("--json", action="store_true", help="print the results as JSON")
    p.set_defaults(func=_cmd_omct)
