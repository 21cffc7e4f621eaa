"""Motion fidelity of shipped scenarios through the chain in one process (no link): for each
scenario and algorithm, per channel (a manoeuvre's judged channels, or all six), the sensed
correlation of the cue with the aircraft, the perception counts of the cue and of the
delivered motion against the aircraft (false / missed / reversed episodes), the correlation
of the delivered motion with the cue, and the peak sensed signals of both pilots against the
threshold; per run, the specific-force difference delivered less requested (RMS) and the
largest head deviation; the setpoints outside a working limit and inside the collision
margin (and the closest approach to an obstacle); the largest difference of the delivered
specific force from the cue's over the first second, raw, divided by the otolith thresholds
(a start lurch; conservative: the thresholds are the sensed signal's).

    .venv/bin/python tools/fidelity.py [--scenarios A,B] [--algos optimal,classical] [--json]

Figures come from JSBSim flights, the cueing stage and the robot motion stage as ``robocue
run`` runs them (the link left out: what it adds is the controller's own motion).
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from aircraft.flight import fly
from aircraft.jsbsim_model import JSBSimFlightModel
from aircraft.motion_axes import MOTION_AXES
from aircraft.scenario import load_scenario, shipped_scenarios
from pipeline.chain.algorithms import make_cueing
from pipeline.chain.motion_chain import MotionChain
from pipeline.cueing.config import load_config
from pipeline.cueing.metrics import evaluate
from pipeline.cueing.stage import CueSeries
from pipeline.run.analysis import near_obstacles
from pipeline.run.delivered import commanded_motion, delivered_motion
from robot.cell import load_cell
from robot.model.clearance_anchor import chain_levers
from robot.model.collision import CollisionFilter
from robot.model.kinematics import RobotModel
from robot.motion.stage import RobotMotionStage


def measure(name: str, algo: str, config, model: RobotModel) -> dict:
    scenario = load_scenario(name)
    chain = MotionChain(make_cueing(algo, config, model), RobotMotionStage(model))
    frames = []
    fly(scenario, JSBSimFlightModel, on_frame=lambda s, _p: frames.append(chain.step(s)))
    series = CueSeries.of([f.cue for f in frames], chain.cueing.events)
    metrics = evaluate(series, config.vestibular.thresholds, config.budget,
                       config.tilt_rate_limit, 1 / 60)
    motion = commanded_motion(model, [f.motion.command for f in frames])
    delivered = delivered_motion(motion, series, config)
    thresholds = config.vestibular.thresholds
    # The start: the delivered specific force against the cue's over the first second, in
    # otolith thresholds (a lurch shows as a difference above 1).
    first = series.t <= series.t[0] + 1.0
    cue_force = series.f_simulator[first]
    delivered_force = np.column_stack([np.interp(series.t[first], motion.t,
                                                 motion.specific_force[:, k]) for k in range(3)])
    start = float((np.abs(delivered_force - cue_force) / thresholds[:3]).max())
    channels = {}
    for k, axis in enumerate(MOTION_AXES):
        if scenario.judged_on and axis not in scenario.judged_on:
            continue
        c, d = metrics.channels[axis], delivered.channels[axis]
        channels[axis] = {
            "cue_correlation": c.perceived_correlation,
            "cue_false_missed_reversed": [c.false_cues, c.missing_cues, c.reversals],
            "delivered_correlation_with_cue": d.correlation_with_cue,
            "delivered_false_missed_reversed": [d.false_cues, d.missing_cues, d.reversals],
            "peak_sensed_aircraft": float(np.abs(series.sensed_aircraft[:, k]).max()),
            "peak_sensed_simulator": float(np.abs(series.sensed_simulator[:, k]).max()),
            "threshold": float(thresholds[k]),
        }
    positions = np.vstack([f.motion.command.positions for f in frames])
    cell = model.cell
    inside, closest = near_obstacles(CollisionFilter(model), chain_levers(model), frames)
    return {"scenario": name, "algorithm": algo, "channels": channels,
            "limit_violations": int(np.sum((positions < cell.lower) | (positions > cell.upper))),
            "inside_collision_margin": inside, "closest_obstacle_m": closest,
            "start_force_difference_thresholds": start,
            "specific_force_difference_rms_m_s2": delivered.specific_force_difference_rms_m_s2,
            "largest_position_deviation_m": delivered.largest_position_deviation_m,
            "robot_events": len(chain.robot.events)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", default=",".join(shipped_scenarios()))
    parser.add_argument("--algos", default="optimal,classical")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    config, model = load_config(), RobotModel(load_cell())
    rows = [measure(s, a, config, model) for s in args.scenarios.split(",")
            for a in args.algos.split(",")]
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    for row in rows:
        print(f"{row['scenario']} / {row['algorithm']}: specific force delivered-cue "
              f"{row['specific_force_difference_rms_m_s2']:.3f} m/s² RMS, head deviation "
              f"{row['largest_position_deviation_m'] * 1000:.1f} mm at most, "
              f"{row['robot_events']} robot events, {row['limit_violations']} limit violations, "
              f"{row['inside_collision_margin']} setpoints inside the collision margin "
              f"(closest {row['closest_obstacle_m']:.3f} m); start: delivered specific force "
              f"within {row['start_force_difference_thresholds']:.2f} thresholds of the cue")
        print(f"  {'chan':5} {'rho cue':>7} {'cue F/M/R':>10} {'delivered F/M/R':>15} "
              f"{'rho deliv~cue':>13} {'peak ac':>8} {'peak sim':>8} {'thresh':>6}")
        for axis, c in row["channels"].items():
            print(f"  {axis:5} {c['cue_correlation']:7.3f} "
                  f"{'/'.join(map(str, c['cue_false_missed_reversed'])):>10} "
                  f"{'/'.join(map(str, c['delivered_false_missed_reversed'])):>15} "
                  f"{c['delivered_correlation_with_cue']:13.3f} {c['peak_sensed_aircraft']:8.2f} "
                  f"{c['peak_sensed_simulator']:8.2f} {c['threshold']:6.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
