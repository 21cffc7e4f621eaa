"""Benchmark: the main job against the flight alone, side by side.

Runs ``robocue fly SCENARIO`` and ``robocue run SCENARIO`` (the whole chain with the bridge
and the mock controller as processes, lockstep on simulated time) alternately --repeats
times, each as a fresh process, and prints each one's wall time and CPU time (user +
system of its whole process tree: the link's processes are the run's children and are
waited for), the medians, the run's wall time over the flight's, and its CPU over its wall
time.

    .venv/bin/python tools/bench_main_job.py [SCENARIO] [--repeats N]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _timed(args: list[str]) -> tuple[float, float]:
    """(wall [s], CPU [s]) of ``robocue ARGS`` and everything it started."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    started = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "pipeline.cli", *args], capture_output=True,
                          text=True)
    wall = time.perf_counter() - started
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise SystemExit(f"robocue {' '.join(args)} failed: {proc.stderr.strip()[-300:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="lrop-08r-circuit")
    parser.add_argument("--repeats", type=int, default=1)
    args = parser.parse_args()
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    flights, runs = [], []
    with tempfile.TemporaryDirectory(prefix="robocue-bench-") as directory:
        for k in range(args.repeats):
            flights.append(_timed(["fly", args.scenario, "--out",
                                   str(Path(directory) / f"fly{k}.db")]))
            runs.append(_timed(["run", args.scenario, "--out", str(Path(directory) / f"run{k}.db"),
                                "--report", str(Path(directory) / f"run{k}.html")]))
            print(f"fly {flights[-1][0]:7.2f} s wall {flights[-1][1]:7.2f} s CPU   "
                  f"run {runs[-1][0]:7.2f} s wall {runs[-1][1]:7.2f} s CPU", flush=True)
    fly_wall = statistics.median(w for w, _ in flights)
    run_wall = statistics.median(w for w, _ in runs)
    run_cpu = statistics.median(c for _, c in runs)
    print(f"{args.scenario}: fly median {fly_wall:.2f} s, run median {run_wall:.2f} s wall / "
          f"{run_cpu:.2f} s CPU; run / fly {run_wall / fly_wall:.1f}x, run CPU / wall "
          f"{run_cpu / run_wall:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
