"""Benchmark: the floor of the main job's lockstep, against the flight alone.

``robocue run`` offline plays every 4 ms controller cycle of the flight as one EGM exchange
between two processes (the mock controller sends, the bridge answers; the next cycle starts
when the reply is in). This measures what those exchanges cost with nothing else to do: two
processes on loopback UDP, one datagram each way a cycle, each side waiting in the kernel
for the other. ``bare``: fixed bytes; ``egm``: each side encoding and decoding its EGM
message with robocue's codec (``robot.link.egm``), nothing more (no servo model, no
reference player, no Zenoh). ``select``: waiting with select() before each receive, as the
bridge and the mock controller do; ``recv``: blocking in recv() alone. Prints per variant
the median and p99 of one round trip [us], the whole flight's cycles at that cost, and that
over the wall time of ``robocue fly SCENARIO`` (measured here, a fresh process), beside
the main job's target of 8 times. On a virtual machine a hand-over to a process asleep on an
idle CPU wakes a halted virtual CPU, which can cost more than the exchange itself: ``taskset
-c 0`` in front of the command puts both sides on one CPU, where a hand-over is a context
switch.

    .venv/bin/python tools/bench_lockstep_floor.py [SCENARIO] [--cycles N]
"""

from __future__ import annotations

import argparse
import select
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

CYCLE = 0.004
"""The controller cycle [s]."""


def _codec():
    from robot.link.egm import decode_robot, parse_sensor, robot_bytes, robot_values, sensor_bytes

    return decode_robot, parse_sensor, robot_bytes, robot_values, sensor_bytes


def _answer(port: int, cycles: int, egm: bool, wait_select: bool) -> None:
    """The bridge's side: answers ``cycles`` datagrams arriving on ``port``."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", port))
    print("ready", flush=True)
    zeros = np.zeros(7)
    decode_robot, _, _, robot_values, sensor_bytes = _codec()
    for k in range(cycles):
        if wait_select:
            select.select([sock], [], [])
        data, address = sock.recvfrom(65535)
        if egm:
            robot_values(decode_robot(data))
            reply = sensor_bytes(k + 1, 4 * k, zeros, zeros, "robot", "same")
        else:
            reply = b"s" * 120
        sock.sendto(reply, address)


def _measure(cycles: int, egm: bool, wait_select: bool) -> np.ndarray:
    """Round-trip times [s] of ``cycles`` exchanges with an answering process."""
    probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    probe.bind(("127.0.0.1", 0))
    port = probe.getsockname()[1]
    probe.close()
    partner = subprocess.Popen(
        [sys.executable, __file__, "--answer", str(port), "--cycles", str(cycles)]
        + (["--egm"] if egm else []) + (["--select"] if wait_select else []),
        stdout=subprocess.PIPE, text=True)
    try:
        if partner.stdout.readline().strip() != "ready":
            raise SystemExit("the answering process did not start")
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.bind(("127.0.0.1", 0))
        sock.settimeout(10.0)  # a partner gone (or a port taken) ends the run, not hangs it
        target = ("127.0.0.1", port)
        feedback = np.zeros(7)
        _, parse_sensor, robot_bytes, _, _ = _codec()
        times = np.empty(cycles)
        clock = time.perf_counter
        for k in range(cycles):
            start = clock()
            if egm:
                data = robot_bytes(k + 1, 4 * k, feedback, feedback, True, "running", "running",
                                   k * CYCLE, "robot", "same")
            else:
                data = b"r" * 240
            sock.sendto(data, target)
            if wait_select:
                select.select([sock], [], [])
            reply = sock.recv(65535)
            if egm:
                parse_sensor(reply)
            times[k] = clock() - start
        sock.close()
        partner.wait(timeout=30)
    finally:
        if partner.poll() is None:
            partner.kill()
            partner.wait()
    return times


def _fly(scenario: str) -> tuple[float, float]:
    """(wall time [s] of ``robocue fly SCENARIO`` in a fresh process, flown duration [s])."""
    from aircraft.recording import read_run

    with tempfile.TemporaryDirectory(prefix="robocue-bench-") as directory:
        out = Path(directory) / "fly.db"
        started = time.perf_counter()
        proc = subprocess.run([sys.executable, "-m", "pipeline.cli", "fly", scenario, "--out",
                               str(out)], capture_output=True, text=True)
        wall = time.perf_counter() - started
        if proc.returncode != 0:
            raise SystemExit(f"robocue fly {scenario} failed: {proc.stderr.strip()[-300:]}")
        _, samples = read_run(out)
    return wall, samples[-1].t


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="lrop-08r-circuit")
    parser.add_argument("--cycles", type=int, default=20000)
    parser.add_argument("--answer", type=int, help=argparse.SUPPRESS)
    parser.add_argument("--egm", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--select", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.answer is not None:
        _answer(args.answer, args.cycles, args.egm, args.select)
        return 0
    fly_wall, duration = _fly(args.scenario)
    flight_cycles = round(duration / CYCLE)
    print(f"robocue fly {args.scenario}: {fly_wall:.2f} s wall, {duration:.1f} s flown, "
          f"{flight_cycles} controller cycles")
    for egm in (False, True):
        for wait_select in (True, False):
            times = _measure(args.cycles, egm, wait_select)
            floor = float(np.mean(times)) * flight_cycles
            name = f"{'egm' if egm else 'bare'}, {'select' if wait_select else 'recv'}"
            print(f"{name:<13} round trip median {np.median(times) * 1e6:6.1f} us, p99 "
                  f"{np.percentile(times, 99) * 1e6:6.1f} us; the flight's cycles "
                  f"{floor:5.1f} s = {floor / fly_wall:4.1f}x fly (target for the whole run: 8x)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
