"""Benchmark: the bridge's reference player per controller cycle, with and without its
clearance guard (the collision check on every outgoing reference).

Plays the joint commands of the robot motion stage for the synthetic head motion of
``robocue publish-joints`` at the 4 ms controller cycle, and prints the median and p99 cost
of one cycle's reference (the work the bridge does off the reply path, between two
controller messages), the share of cycles whose check needed collision queries, and the
ratio of the two.

    .venv/bin/python tools/bench_bridge.py [--seconds S] [--amplitude A]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from pipeline.chain.synthetic_publisher import synthetic_head
from robot.cell import load_cell
from robot.link.config import load_link
from robot.link.messages import ReceivedCommand
from robot.link.reference_player import ReferencePlayer
from robot.model.kinematics import RobotModel
from robot.motion.stage import RobotMotionStage

CYCLE = 0.004


def _commands(cell, model, seconds: float, amplitude: float):
    stage = RobotMotionStage(model)
    stage.reset()
    return [stage.step(k / 60, *synthetic_head(k / 60, amplitude)).command
            for k in range(int(seconds * 60))]


def _play(cell, model, commands, guarded: bool) -> tuple[np.ndarray, int]:
    """Cycle costs [s] and the number of collision queries and anchor measurements made."""
    player = ReferencePlayer(cell, load_link().bridge, CYCLE, model=model if guarded else None)
    queried = [0]
    if guarded:
        guard = player.clearance
        for owner, name in ((guard.collision, "safe"), (guard.collision, "clearance"),
                            (guard.anchor, "measure")):
            original = getattr(owner, name)

            def counted(*args, _original=original, **kwargs):
                queried[0] += 1
                return _original(*args, **kwargs)

            setattr(owner, name, counted)
    costs, sent, clock = [], 0, time.perf_counter
    for n in range(int(len(commands) / 60 / CYCLE)):
        now = n * CYCLE
        while sent < len(commands) and sent / 60 <= now:
            player.add(ReceivedCommand(commands[sent], sent + 1, 0, "bench"), now)
            sent += 1
        start = clock()
        player.next(now, cell.neutral)
        costs.append(clock() - start)
    return np.array(costs), queried[0]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--amplitude", type=float, default=1.0)
    args = parser.parse_args()
    cell = load_cell()
    model = RobotModel(cell)
    commands = _commands(cell, model, args.seconds, args.amplitude)
    results = {}
    for guarded in (False, True):
        costs, queried = _play(cell, model, commands, guarded)
        results[guarded] = costs
        name = "with the clearance guard" if guarded else "limit guard only"
        print(f"{name:26s} median {np.median(costs) * 1e6:7.1f} us   p99 "
              f"{np.percentile(costs, 99) * 1e6:7.1f} us   max {costs.max() * 1e6:7.1f} us"
              + (f"   queries and anchors {queried} ({queried / len(costs):.1%} of cycles)"
                 if guarded else ""))
    ratio_median = np.median(results[True]) / np.median(results[False])
    ratio_p99 = np.percentile(results[True], 99) / np.percentile(results[False], 99)
    print(f"ratio guarded/unguarded: median {ratio_median:.2f}, p99 {ratio_p99:.2f} "
          f"({len(results[True])} cycles of {CYCLE * 1000:.0f} ms)")


if __name__ == "__main__":
    main()
