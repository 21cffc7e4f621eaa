"""Cueing algorithms side by side on the delivered motion: for each scenario, each algorithm
(classical, optimal, ga with --filter, mpc, mpc with the known future) through the chain in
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
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from aircraft.flight import fly  # noqa: E402
from aircraft.jsbsim_model import JSBSimFlightModel  # noqa: E402
from aircraft.motion_axes import MOTION_AXES  # noqa: E402
from aircraft.scenario import load_scenario, shipped_scenarios  # noqa: E402
from pipeline.chain.algorithms import make_cueing  # noqa: E402
from pipeline.chain.delivered import commanded_motion, delivered_motion  # noqa: E402
from pipeline.chain.motion_chain import MotionChain  # noqa: E402
from pipeline.chain.run_analysis import near_obstacles  # noqa: E402
from pipeline.cueing.config import load_config  # noqa: E402
from pipeline.cueing.stage import CueSeries  # noqa: E402
from robot.cell import load_cell  # noqa: E402
from robot.model.clearance_anchor import chain_levers  # noqa: E402
from robot.model.collision import CollisionFilter  # noqa: E402
from robot.model.kinematics import RobotModel  # noqa: E402
from robot.motion.stage import RobotMotionStage  # noqa: E402

FUTURE = "+future"


def measure(name: str, samples: list, algo: str, config, model: RobotModel, filters) -> dict:
    base = algo.removesuffix(FUTURE)
    cueing = make_cueing(base, config, model, filters=filters,
                         future=samples if algo.endswith(FUTURE) else None)
    chain = MotionChain(cueing, RobotMotionStage(model))
    costs, frames = [], []
    for s in samples:
        started = time.perf_counter()
        frames.append(chain.step(s))
        costs.append(time.perf_counter() - started)
    series = CueSeries.of([f.cue for f in frames], chain.cueing.events)
    delivered = delivered_motion(commanded_motion(model, [f.motion.command for f in frames]),
                                 series, config)
    judged = load_scenario(name).judged_on or MOTION_AXES
    positions = np.vstack([f.motion.command.positions for f in frames])
    cell = model.cell
    inside, closest = near_obstacles(CollisionFilter(model), chain_levers(model), frames)
    ms = np.array(costs) * 1e3
    row = {"scenario": name, "algorithm": algo,
           "delivered_total_sensed_error": delivered.total_perceived_rms_error,
           "correlation": {a: delivered.channels[a].correlation_with_aircraft for a in judged},
           "reversals": {a: c.reversals for a, c in delivered.channels.items()},
           "limit_violations": int(np.sum((positions < cell.lower) | (positions > cell.upper))),
           "inside_collision_margin": inside, "closest_obstacle_m": closest,
           "robot_events": len(chain.robot.events),
           "frame_ms": {"median": float(np.median(ms)), "p99": float(np.percentile(ms, 99))}}
    if base == "mpc":
        whole, qp = (np.array(cueing.solve_times) * 1e3).T
        row["mpc"] = {"braked": cueing.braked,
                      "mpc_frame_ms": {"median": float(np.median(whole)),
                                       "p99": float(np.percentile(whole, 99))},
                      "qp_ms": {"median": float(np.median(qp)), "p99": float(np.percentile(qp, 99))}}
    return row


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", default=",".join(shipped_scenarios()))
    parser.add_argument("--algos", default="classical,optimal,mpc,mpc+future")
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
        samples = _flown(name)
        scenario_rows = [measure(name, samples, a, config, model, filters)
                         for a in args.algos.split(",")]
        optimal = next((r for r in scenario_rows if r["algorithm"] == "optimal"), None)
        for r in scenario_rows:
            r["ratio_to_optimal"] = (r["delivered_total_sensed_error"]
                                     / optimal["delivered_total_sensed_error"]
                                     if optimal else None)
        rows += scenario_rows
        if not args.json:
            _print(scenario_rows)
    if args.json:
        print(json.dumps(rows, indent=2))
    return 0


def _flown(name: str) -> list:
    samples = []
    fly(load_scenario(name), JSBSimFlightModel, on_frame=lambda s, _p: samples.append(s))
    return samples


def _print(rows: list[dict]) -> None:
    print(rows[0]["scenario"])
    for r in rows:
        ratio = f"{r['ratio_to_optimal']:.2f}" if r["ratio_to_optimal"] is not None else "-"
        line = (f"  {r['algorithm']:11} total {r['delivered_total_sensed_error']:6.3f} "
                f"(x{ratio} optimal)  rho " + " ".join(f"{a} {c:.2f}"
                                                      for a, c in r["correlation"].items())
                + f"  reversals {sum(r['reversals'].values())}  limits {r['limit_violations']}"
                f"  margin {r['inside_collision_margin']}  frame {r['frame_ms']['median']:.2f}/"
                f"{r['frame_ms']['p99']:.2f} ms")
        if "mpc" in r:
            m = r["mpc"]
            line += (f"  mpc {m['mpc_frame_ms']['median']:.2f}/{m['mpc_frame_ms']['p99']:.2f} ms"
                     f" (qp {m['qp_ms']['median']:.2f}/{m['qp_ms']['p99']:.2f})"
                     f"  braked {m['braked']}")
        print(line, flush=True)


if __name__ == "__main__":
    raise SystemExit(main())
