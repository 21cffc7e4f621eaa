"""The joint-space MPC's cost, offline: the whole frame (linearisation, condensing, solve)
per 60 Hz frame on a scenario flown by JSBSim, median and p99, and each QP solver of
:data:`pipeline.mpc.solvers.SOLVERS` on the same problems (recorded from the run),
with their agreement: solved count, median and p99 solve time, largest constraint
violation and objective difference from the default solver's; and the forecast of the
aircraft's input alone (:mod:`pipeline.mpc.prediction`), as shipped and held, per frame.

    .venv/bin/python tools/bench_mpc.py [SCENARIO] [--frames N] [--solvers daqp,osqp,...]
"""

from __future__ import annotations

import os

# Single-threaded BLAS, as robocue's commands run (pipeline/cli/__init__.py): before numpy.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import time  # noqa: E402
from dataclasses import replace  # noqa: E402

import numpy as np  # noqa: E402

from aircraft.flight import fly  # noqa: E402
from aircraft.jsbsim_model import JSBSimFlightModel  # noqa: E402
from aircraft.scenario import load_scenario  # noqa: E402
from aircraft.units import G0  # noqa: E402
from pipeline.cueing.config import load_config  # noqa: E402
from pipeline.mpc.prediction import InputPredictor  # noqa: E402
from pipeline.mpc.problem import JointSpaceMpc  # noqa: E402
from pipeline.mpc.solvers import SOLVERS  # noqa: E402
from robot.cell import load_cell  # noqa: E402
from robot.model.kinematics import RobotModel  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="manoeuvre-power-step")
    parser.add_argument("--frames", type=int, default=1200)
    parser.add_argument("--solvers", default=",".join(SOLVERS),
                        help="the solvers to compare on the recorded problems")
    args = parser.parse_args()
    samples = []
    fly(load_scenario(args.scenario), JSBSimFlightModel, on_frame=lambda s, _p: samples.append(s))
    samples = samples[:args.frames + 1]
    model = RobotModel(load_cell())
    mpc = JointSpaceMpc(model, replace(load_config().mpc, deadline_s=None))
    inputs = [np.array((s.fx, s.fy, s.fz + G0, s.p, s.q, s.r)) for s in samples]
    mpc.reset(model.cell.neutral, inputs[0])
    problems, frames = [], []
    for u in inputs[1:]:
        frames.append(mpc.step(u))
        problems.append((mpc.last_problem, mpc.last_start))
    cost = np.array([f.solve_s for f in frames]) * 1e3
    print(f"{args.scenario}, {len(frames)} frames, {len(problems[0][0].gradient)} variables, "
          f"{len(problems[0][0].rows_lower)} constraints besides the bounds")
    print(f"whole MPC frame ({mpc.solve.__name__}): median {np.median(cost):.2f} ms, "
          f"p99 {np.percentile(cost, 99):.2f} ms, failed solves {mpc.failures}")
    params = mpc.weights
    medians = {}
    for label, identify in (("identified", params.identify_s), ("held", (0.0,) * 6)):
        predictor = InputPredictor(mpc.steps, params.reference_decay_s, params.trend_s, identify)
        predictor.reset(inputs[0])
        times = []
        for u in inputs[1:]:
            begun = time.perf_counter()
            predictor.rows(u)
            times.append(time.perf_counter() - begun)
        us = np.array(times) * 1e6
        medians[label] = np.median(us)
        print(f"forecast, {label:10}: median {np.median(us):6.1f} us, p99 "
              f"{np.percentile(us, 99):6.1f} us")
    print(f"forecast identified / held: {medians['identified'] / medians['held']:.1f}x")
    reference = None
    for name in args.solvers.split(","):
        solve = SOLVERS[name]
        times, objectives, worst, solved = [], [], 0.0, 0
        for qp, start in problems:
            begun = time.perf_counter()
            z, ok = solve(qp, start)
            times.append(time.perf_counter() - begun)
            solved += ok
            objectives.append(qp.objective(z))
            worst = max(worst, qp.violation(z))
        objectives = np.array(objectives)
        if reference is None:
            reference = objectives
        spread = np.max(np.abs(objectives - reference) / (np.abs(reference) + 1e-9))
        ms = np.array(times) * 1e3
        print(f"  {name:9} solved {solved}/{len(problems)}  median {np.median(ms):7.3f} ms  "
              f"p99 {np.percentile(ms, 99):7.3f} ms  largest violation {worst:.1e}  "
              f"objective vs {next(iter(SOLVERS))} {spread:.1e}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
