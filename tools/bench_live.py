"""Benchmark: a live flight in real time, 60 s (by default) with a scripted pilot over Zenoh
through the bridge and the mock controller, recorded (``--out``); flown without the 3-D
view, then with it (``--view``, its own process: no browser, then headless Chromium
watching), one after
the other on this machine. Prints per flight the frames recorded against S × 60 + 1, the
late frames (target below 0.5 %; with the view no more than without), the worst lateness,
the robot poses the view drew and the controller's faults.

    .venv/bin/python tools/bench_live.py [--seconds S] [--modes plain,view,browser,idle-browser]
        [--repeats N]

``idle-browser``: the page served and watched, but not fed (the browser's load on this
machine without the view's work), to tell the two apart.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import tempfile
import threading
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from aircraft.recording import read_run  # noqa: E402
from pipeline.chain.motion_chain import MotionChain  # noqa: E402
from pipeline.cli.view import follower  # noqa: E402
from pipeline.cueing.config import load_config  # noqa: E402
from pipeline.cueing.washouts.registry import make_stage  # noqa: E402
from pipeline.live.flight import live  # noqa: E402
from pipeline.live.recording import LiveRecording  # noqa: E402
from pipeline.live.scripted_pilot import ScriptedPilot  # noqa: E402
from robot.cell import load_cell  # noqa: E402
from robot.link.ports import free_port  # noqa: E402
from robot.model.kinematics import RobotModel  # noqa: E402
from robot.motion.stage import RobotMotionStage  # noqa: E402


def fly(seconds: float, mode: str, directory: Path) -> dict:
    cell = load_cell()
    chain = MotionChain(make_stage("optimal", load_config()), RobotMotionStage(RobotModel(cell)))
    database = directory / f"live-{mode}.db"
    pilots, on_frame = [], None
    with contextlib.ExitStack() as stack:
        if mode != "plain":
            from pipeline.view.live_feed import LiveView

            view = stack.enter_context(LiveView(cell, "127.0.0.1", free_port(), "live"))
            on_frame = None if mode == "idle-browser" else follower(view)
            if mode in ("browser", "idle-browser"):
                from tests.pipeline.view.browser import chromium_page, settled

                settled(stack.enter_context(chromium_page(view.url)), 1.0, 20.0)
        recording = stack.enter_context(LiveRecording(database))
        run_dir = stack.enter_context(tempfile.TemporaryDirectory())
        try:
            outcome = live(chain, "c172p", "LROP/08R", seconds, Path(run_dir), threading.Event(),
                           on_frame=on_frame, recording=recording,
                           on_started=lambda link: pilots.append(ScriptedPilot(link).start()))
        finally:
            for pilot in pilots:
                pilot.stop()
    info, samples = read_run(database)
    return {"mode": mode, "frames": outcome.frames, "recorded": len(samples),
            "late": outcome.late_frames, "worst_ms": outcome.worst_late_s * 1000,
            "faults": outcome.controller_faults, "status": info.status}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--modes", default="plain,view,browser,idle-browser")
    parser.add_argument("--repeats", type=int, default=1,
                        help="rounds of the modes, alternating (the host's noise is large)")
    args = parser.parse_args()
    expected = int(round(args.seconds * 60)) + 1
    modes = args.modes.split(",")
    with tempfile.TemporaryDirectory() as directory:
        results = [fly(args.seconds, mode, Path(directory))
                   for _ in range(args.repeats) for mode in modes]
    print(f"live flight of {args.seconds:.0f} s, scripted pilot, recorded; expected "
          f"{expected} frames")
    print(f"{'mode':12} {'frames':>7} {'recorded':>9} {'late':>6} {'late %':>7} "
          f"{'worst ms':>9} {'faults':>6}  status")
    for r in results:
        print(f"{r['mode']:12} {r['frames']:7d} {r['recorded']:9d} {r['late']:6d} "
              f"{r['late'] / max(r['frames'], 1):7.2%} {r['worst_ms']:9.1f} "
              f"{r['faults']:6d}  {r['status']}")
    late = {mode: sorted(r["late"] for r in results if r["mode"] == mode) for mode in modes}
    median = {mode: values[len(values) // 2] for mode, values in late.items()}
    for mode in modes:
        line = f"{mode}: late frames {late[mode]} (median {median[mode]})"
        if "plain" in median and mode != "plain":
            line += (f" against {median['plain']} without the view "
                     f"({'no more' if median[mode] <= median['plain'] else 'MORE'})")
        print(line)


if __name__ == "__main__":
    main()
