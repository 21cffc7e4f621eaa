"""Cueing algorithms side by side on one flight, measured on the delivered motion: each
algorithm's chain in one process (cueing, then the robot stage) over the same aircraft
samples, and what reaches the pilot (:mod:`pipeline.run.delivered`) against the aircraft.

Per algorithm: the delivered total sensed error (threshold units) and its ratio to the
optimal washout's, the delivered sensed correlation with the aircraft in the judged channels,
the reversals above threshold, setpoints outside a working limit and inside the collision
margin, robot events, the chain's cost per frame [ms] and, for the MPC, its frame and QP
times and the frames it braked. ``ALGORITHM+future`` runs the MPC on the flight's known
future.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from aircraft.motion_axes import MOTION_AXES
from aircraft.sample import AircraftSample
from pipeline.chain.algorithms import MPC, make_cueing, parse_label
from pipeline.chain.motion_chain import MotionChain
from pipeline.cueing.config import CueingConfig
from pipeline.cueing.stage import CueSeries
from pipeline.cueing.washouts.filter_set import FilterSet
from pipeline.run.analysis import near_obstacles
from pipeline.run.delivered import commanded_motion, delivered_motion
from robot.model.clearance_anchor import chain_levers
from robot.model.collision import CollisionFilter
from robot.model.kinematics import RobotModel
from robot.motion.stage import RobotMotionStage


def _ms(values) -> dict[str, float]:
    ms = np.asarray(values) * 1e3
    return {"median": float(np.median(ms)), "p99": float(np.percentile(ms, 99))}


@dataclass(frozen=True)
class ComparedRun:
    """One algorithm on one flight (see the module docstring); ``to_json`` for reports."""

    algorithm: str
    total_sensed_error: float
    correlation: dict[str, float]
    reversals: dict[str, int]
    limit_violations: int
    inside_collision_margin: int
    closest_obstacle_m: float
    robot_events: int
    frame_ms: dict[str, float]
    mpc: dict | None
    ratio_to_optimal: float | None = None

    def to_json(self) -> dict:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def compare_one(samples: list[AircraftSample], algo: str, config: CueingConfig,
                model: RobotModel, filters: FilterSet | None = None,
                judged: tuple[str, ...] = ()) -> ComparedRun:
    """``algo`` over ``samples``; the correlation in ``judged`` channels (all six if none)."""
    base, known_future = parse_label(algo)
    cueing = make_cueing(base, config, model, filters=filters,
                         future=samples if known_future else None)
    chain = MotionChain(cueing, RobotMotionStage(model))
    costs, frames = [], []
    clock = time.perf_counter
    for s in samples:
        started = clock()
        frames.append(chain.step(s))
        costs.append(clock() - started)
    series = CueSeries.of([f.cue for f in frames], chain.cueing.events)
    delivered = delivered_motion(commanded_motion(model, [f.motion.command for f in frames]),
                                 series, config)
    positions = np.vstack([f.motion.command.positions for f in frames])
    cell = model.cell
    inside, closest = near_obstacles(CollisionFilter(model), chain_levers(model), frames)
    mpc = None
    if base == MPC:
        whole, qp = np.array(cueing.solve_times).T
        mpc = {"braked": cueing.braked, "frame_ms": _ms(whole), "qp_ms": _ms(qp)}
    return ComparedRun(
        algo, delivered.total_perceived_rms_error,
        {a: delivered.channels[a].correlation_with_aircraft for a in (judged or MOTION_AXES)},
        {a: c.reversals for a, c in delivered.channels.items()},
        int(np.sum((positions < cell.lower) | (positions > cell.upper))), inside, closest,
        len(chain.robot.events), _ms(costs), mpc)


def compare(samples: list[AircraftSample], algos: tuple[str, ...], config: CueingConfig,
            model: RobotModel, filters: FilterSet | None = None,
            judged: tuple[str, ...] = ()) -> list[ComparedRun]:
    """Every algorithm of ``algos`` over ``samples``, with its ratio to the optimal's."""
    runs = [compare_one(samples, a, config, model, filters, judged) for a in algos]
    optimal = next((r for r in runs if r.algorithm == "optimal"), None)
    if optimal is None or optimal.total_sensed_error <= 0:
        return runs
    return [ComparedRun(**{**r.to_json(),
                           "ratio_to_optimal": r.total_sensed_error / optimal.total_sensed_error})
            for r in runs]
