"""Benchmark: a live flight in real time, 60 s (by default) with a scripted pilot over Zenoh
through the bridge and the mock controller; prints the late frames (target fewer than
0.5 %), the worst lateness and the controller's faults.

    .venv/bin/python tools/bench_live.py [--seconds S]
"""

from __future__ import annotations

import argparse
import tempfile
import threading
from pathlib import Path

from pipeline.chain.live import live
from pipeline.chain.motion_chain import MotionChain
from pipeline.chain.scripted_pilot import ScriptedPilot
from pipeline.cueing.config import load_config
from pipeline.cueing.washouts.registry import make_stage
from robot.cell import load_cell
from robot.model.kinematics import RobotModel
from robot.motion.stage import RobotMotionStage


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0)
    args = parser.parse_args()
    chain = MotionChain(make_stage("optimal", load_config()),
                        RobotMotionStage(RobotModel(load_cell())))
    pilots = []
    with tempfile.TemporaryDirectory() as directory:
        try:
            outcome = live(chain, "c172p", "LROP/08R", args.seconds, Path(directory),
                           threading.Event(),
                           on_started=lambda link: pilots.append(ScriptedPilot(link).start()))
        finally:
            for pilot in pilots:
                pilot.stop()
    late = outcome.late_frames / max(outcome.frames, 1)
    print(f"frames              {outcome.frames} at 60 Hz ({args.seconds:.0f} s), controls "
          f"received {outcome.controls_received}, pauses {outcome.pauses}")
    print(f"late frames         {outcome.late_frames} ({late:.2%}; target below 0.5 %), worst "
          f"{outcome.worst_late_s * 1000:.1f} ms late")
    print(f"controller          {outcome.controller_faults} faults")


if __name__ == "__main__":
    main()
