"""Benchmark: ``robocue evaluate`` in this process and on a local Dask cluster, side by side.

The same matrix (all shipped scenarios × classical and optimal by default) run sequentially
and on a local cluster of --workers processes, alternately --repeats times; prints each wall
time (the cluster's including its start and its workers' imports), the medians and their
ratio, and whether the two gave the same numbers (the wall-clock measures aside).

    .venv/bin/python tools/bench_evaluate.py [--scenarios A,B] [--algos classical,optimal]
                                             [--workers 2] [--repeats 1]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as robocue's commands run: before numpy

import argparse  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402

from aircraft.scenario import shipped_scenarios  # noqa: E402
from pipeline.evaluate.batch import (  # noqa: E402
    FlightSource,
    forget_loaded,
    local_client,
    matrix,
    run_on_dask,
    run_sequential,
)


def _numbers(results) -> list[str]:
    return [json.dumps({k: v for k, v in r.to_json().items() if k not in ("frame_ms", "mpc")},
                       sort_keys=True) for r in results]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", default=",".join(shipped_scenarios()))
    parser.add_argument("--algos", default="classical,optimal")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=1)
    args = parser.parse_args()
    cells = matrix([FlightSource("scenario", n) for n in args.scenarios.split(",")],
                   args.algos.split(","))
    sequential, distributed, same = [], [], True
    for _ in range(args.repeats):
        started = time.perf_counter()
        # A fresh process's state for the sequential run too: no model kept over.
        forget_loaded()
        plain = run_sequential(cells)
        sequential.append(time.perf_counter() - started)
        started = time.perf_counter()
        with local_client(args.workers) as client:
            spread = run_on_dask(cells, client)
        distributed.append(time.perf_counter() - started)
        same = same and _numbers(plain) == _numbers(spread)
        print(f"sequential {sequential[-1]:6.1f} s   {args.workers} workers "
              f"{distributed[-1]:6.1f} s", flush=True)
    s, d = statistics.median(sequential), statistics.median(distributed)
    print(f"{len(cells)} cells: sequential median {s:.1f} s, {args.workers} workers median "
          f"{d:.1f} s, ratio {d / s:.2f}; same numbers: {'yes' if same else 'NO'}")
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
