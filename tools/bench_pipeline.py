"""Benchmark: the frame budget of the whole motion chain in one process.

Flies a scenario (the LROP circuit by default) with JSBSim and runs every frame through the
chain as it comes: flight model, cueing (optimal washout), robot motion (IK, collision
filter, Ruckig) and the joint command encoded and put on Zenoh (a loopback peer session).
Prints p50/p99 per stage and end to end (flight frame to command published; target p99
below 2 ms against the 16.7 ms frame), and the offline throughput as a multiple of real time
(target 30× or faster).

    .venv/bin/python tools/bench_pipeline.py [SCENARIO] [--algo optimal|classical]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from aircraft.flight import fly
from aircraft.jsbsim_model import JSBSimFlightModel
from aircraft.scenario import load_scenario
from pipeline.chain.motion_chain import STAGES, MotionChain
from pipeline.cueing.config import load_config
from pipeline.cueing.washouts.registry import make_stage
from robot.cell import load_cell
from robot.link.command_publisher import JointCommandPublisher
from robot.link.config import load_link
from robot.link.launcher import link_toml
from robot.link.ports import free_port
from robot.link.zenoh_session import Keys, open_session
from robot.model.kinematics import RobotModel
from robot.motion.stage import RobotMotionStage


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="lrop-08r-circuit")
    parser.add_argument("--algo", default="optimal", choices=("optimal", "classical"))
    args = parser.parse_args()

    with tempfile.TemporaryDirectory() as directory:
        path = Path(directory) / "link.toml"
        path.write_text(link_toml("bench", free_port(), free_port(), free_port(), "same", 0.004, 0.1))
        link = load_link(path)
        session = open_session(link, listen=True)
        publisher = JointCommandPublisher(session, Keys.of(link), "bench")
        chain = MotionChain(make_stage(args.algo, load_config()),
                            RobotMotionStage(RobotModel(load_cell())), publisher.put)
        frames = []
        clock = time.perf_counter
        mark = [clock()]

        def on_frame(sample, _phase) -> None:
            flight_cost = clock() - mark[0]
            frames.append(chain.step(sample, flight_cost))
            mark[0] = clock()

        began = clock()
        result = fly(load_scenario(args.scenario), JSBSimFlightModel, on_frame=on_frame)
        wall = clock() - began
        publisher.undeclare()
        session.close()
    costs = np.array([f.costs for f in frames]) * 1e6
    totals = costs.sum(axis=1)
    simulated = result.samples[-1].t
    print(f"input               {args.scenario}: {len(frames)} frames, {simulated:.1f} s simulated, "
          f"{args.algo} washout")
    for k, name in enumerate(STAGES):
        column = costs[:, k]
        print(f"{name:19} median {np.median(column):7.1f} us  p99 {np.percentile(column, 99):7.1f} us")
    print(f"end to end          median {np.median(totals):7.1f} us  p99 {np.percentile(totals, 99):7.1f} us  "
          f"max {totals.max():7.1f} us  (target p99 below 2000 us; frame 16667 us)")
    print(f"offline throughput  {wall:.2f} s wall, {simulated / wall:.1f}x real time (target 30x)")
    events = sum(1 for f in frames if not f.motion.reached)
    print(f"robot               {events} frames with an unreached head pose, "
          f"{len(chain.robot.events)} robot events")


if __name__ == "__main__":
    main()
