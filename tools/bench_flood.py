"""The bridge's reply latency with and without a flood of foreign datagrams.

A ``robocue bridge`` process serves EGM on loopback; this process plays the controller (an
EgmRobot every 4 ms, the bridge's reply timed from send to receipt) while another process
sends ``--flood`` datagrams (half well-formed EgmRobot, half garbage) from a port of the
controller's address as fast as it can, ``--rounds`` times over. Printed: round-trip
p50/p99/max per mode, the cycles without a reply within the 4 ms cycle, the ratio of the
flood's p99 to the quiet one's, and the bridge's own counters (its reply latency is from
the kernel's receipt to the reply).

    .venv/bin/python tools/bench_flood.py [--flood N] [--rounds R] [--seconds S]
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from robot.cell import load_cell  # noqa: E402
from robot.link.egm import robot_bytes  # noqa: E402
from robot.link.launcher import link_toml  # noqa: E402
from robot.link.ports import free_port  # noqa: E402

CYCLE = 0.004


def _flood(port: int, count: int, rounds: int, ready) -> None:
    cell = load_cell()
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    good = robot_bytes(1, 0, cell.neutral, cell.neutral, True, "running", "running", 0.0)
    garbage = os.urandom(len(good))
    ready.wait()
    for n in range(count * rounds):
        try:
            sock.sendto(good if n % 2 else garbage, ("127.0.0.1", port))
        except OSError:
            pass


def _exchange_for(sock, port: int, start_seq: int, seconds: float | None,
                  until=None) -> tuple[list[float], int, int]:
    """Cycles of 4 ms: send, wait for the reply (at most a cycle); returns the round trips
    [s], the cycles without a reply, and the next sequence number."""
    cell = load_cell()
    times, missed, seq = [], 0, start_seq
    end = None if seconds is None else time.monotonic() + seconds
    deadline = time.monotonic()
    while (end is None or time.monotonic() < end) and (until is None or until()):
        deadline += CYCLE
        data = robot_bytes(seq, seq * 4, cell.neutral, cell.neutral, True, "running",
                           "running", seq * CYCLE)
        sent = time.perf_counter()
        sock.sendto(data, ("127.0.0.1", port))
        seq += 1
        sock.settimeout(max(deadline - time.monotonic(), 0.0005))
        try:
            sock.recv(65535)
            times.append(time.perf_counter() - sent)
        except socket.timeout:
            missed += 1
        pause = deadline - time.monotonic()
        if pause > 0:
            time.sleep(pause)
        # late replies of a missed cycle are drained so they are not taken for the next
        sock.setblocking(False)
        try:
            while True:
                sock.recv(65535)
        except BlockingIOError:
            pass
        sock.setblocking(True)
    return times, missed, seq


def _summary(name: str, times: list[float], missed: int) -> dict:
    t = np.array(times) * 1e3
    row = {"mode": name, "cycles": len(times) + missed, "missed": missed,
           "p50_ms": float(np.median(t)), "p99_ms": float(np.percentile(t, 99)),
           "max_ms": float(t.max())}
    print(f"{name:12} cycles {row['cycles']:6d}  missed {missed:5d}  p50 {row['p50_ms']:.3f} ms"
          f"  p99 {row['p99_ms']:.3f} ms  max {row['max_ms']:.3f} ms", flush=True)
    return row


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--flood", type=int, default=20_000, help="foreign datagrams (20000)")
    parser.add_argument("--rounds", type=int, default=20,
                        help="the flood sent this many times over, back to back (20)")
    parser.add_argument("--seconds", type=float, default=5.0, help="quiet window [s] (5)")
    args = parser.parse_args()
    try:  # the controller's side runs as the controller would: real-time, where allowed
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(40))
    except (OSError, AttributeError):
        print("(the controller's side on ordinary scheduling: no SCHED_FIFO here)")
    with tempfile.TemporaryDirectory() as directory:
        port = free_port(socket.SOCK_DGRAM)
        path = Path(directory) / "link.toml"
        path.write_text(link_toml("flood", free_port(), port, free_port(socket.SOCK_DGRAM),
                                  watchdog=0.1))
        bridge = subprocess.Popen([sys.executable, "-m", "pipeline.cli", "bridge", "--link",
                                   str(path)], cwd=ROOT, stdout=subprocess.PIPE,
                                  stderr=subprocess.DEVNULL, text=True)
        try:
            bridge.stdout.readline()
            sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            sock.bind(("127.0.0.1", 0))
            _, _, seq = _exchange_for(sock, port, 1, 1.0)  # warm-up, binds the channel
            quiet = _summary("quiet", *_exchange_for(sock, port, seq, args.seconds)[:2])
            ready = multiprocessing.Event()
            flooder = multiprocessing.Process(target=_flood, args=(port, args.flood, args.rounds,
                                                                   ready))
            flooder.start()
            ready.set()
            times, missed, _ = _exchange_for(sock, port, seq + 10_000, None,
                                             until=flooder.is_alive)
            flooder.join()
            flooded = _summary(f"flood {args.flood}x{args.rounds}", times, missed)
            print(f"p99 flood / quiet: {flooded['p99_ms'] / quiet['p99_ms']:.2f}; "
                  f"p99 within the 4 ms cycle: {flooded['p99_ms'] <= 4.0}", flush=True)
        finally:
            bridge.terminate()
            out, _ = bridge.communicate(timeout=20)
        status = json.loads(out.strip().splitlines()[-1])
        # The bridge's JSON leaves out counters that are zero (protobuf's JSON form).
        print("bridge:", {k: status.get(k, 0) for k in ("replies", "dropped_foreign",
                                                      "dropped_malformed", "reply_p99_us",
                                                      "reply_max_us")})
    return 0


if __name__ == "__main__":
    sys.exit(main())
