"""Cueing algorithms side by side on the delivered motion: for each scenario, each algorithm
(classical, optimal, ga with --filter, mpc, mpc with the known future;
pipeline/evaluate/comparison.py) through the chain in
one process (JSBSim flight flown once, the robot stage after the cueing), the total sensed
error of the delivered motion against the aircraft (threshold units) and its ratio to the
optimal washout's, the delivered sensed correlation with the aircraft in the scenario's
judged channels (all six where it names none), the reversals above threshold, setpoints
outside a working limit and inside the collision margin, robot events, MPC frames braked,
and the chain's cost per frame (median and p99) with, for the MPC, its own (linearisation,
condensing and solve).

    .venv/bin/python tools/compare.py [--scenarios A,B] [--algos classical,optimal,mpc,mpc+future]
                                      [--filter GA.toml] [--json]
"""

from __future__ import annotations

import os

# Single-threaded BLAS, as robocue's commands run (pipeline/cli/__init__.py): before numpy.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
from pathlib import Path  # noqa: E402

from aircraft.scenario import shipped_scenarios  # noqa: E402
from pipeline.chain.algorithms import LABELS  # noqa: E402
from pipeline.cueing.config import load_config  # noqa: E402
from pipeline.evaluate.batch import FlightSource, fly_flight  # noqa: E402
from pipeline.evaluate.comparison import compare  # noqa: E402
from robot.cell import load_cell  # noqa: E402
from robot.model.kinematics import RobotModel  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", default=",".join(shipped_scenarios()))
    parser.add_argument("--algos", default="classical,optimal,mpc,mpc+future",
                        help=f"comma-separated, of {', '.join(LABELS)}")
    parser.add_argument("--filter", help="the GA's filter file (for --algos ga)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    config, model = load_config(), RobotModel(load_cell())
    filters = None
    if args.filter:
        from pipeline.cueing.washouts.ga import load_tuned_filters

        filters = load_tuned_filters(Path(args.filter))
    rows = []
    for name in args.scenarios.split(","):
        samples, judged = fly_flight(FlightSource("scenario", name))
        runs = compare(list(samples), tuple(args.algos.split(",")), config, model, filters,
                       judged)
        scenario_rows = [{"scenario": name, **r.to_json()} for r in runs]
        rows += scenario_rows
        if not args.json:
            _print(scenario_rows)
    if args.json:
        print(json.dumps(rows, indent=2))
    return 0


def _print(rows: list[dict]) -> None:
    print(rows[0]["scenario"])
    for r in rows:
        ratio = f"{r['ratio_to_optimal']:.2f}" if r["ratio_to_optimal"] is not None else "-"
        line = (f"  {r['algorithm']:11} total {r['total_sensed_error']:6.3f} "
                f"(x{ratio} optimal)  rho " + " ".join(f"{a} {c:.2f}"
                                                      for a, c in r["correlation"].items())
                + f"  reversals {sum(r['reversals'].values())}  limits {r['limit_violations']}"
                f"  margin {r['inside_collision_margin']}  frame {r['frame_ms']['median']:.2f}/"
                f"{r['frame_ms']['p99']:.2f} ms")
        if r["mpc"]:
            m = r["mpc"]
            line += (f"  mpc {m['frame_ms']['median']:.2f}/{m['frame_ms']['p99']:.2f} ms"
                     f" (qp {m['qp_ms']['median']:.2f}/{m['qp_ms']['p99']:.2f})"
                     f"  braked {m['braked']}")
        print(line, flush=True)


if __name__ == "__main__":
    raise SystemExit(main())
