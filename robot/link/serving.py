"""Serving the link's two processes next to the controller: the EGM bridge and the mock
controller, each until SIGINT or SIGTERM (a clean stop: the bridge first brings the robot to
rest), one line when it serves and its counters as one JSON line at the end.

``robocue bridge`` and ``robocue mock-robot`` serve through here, and so does
``python -m robot.link`` (:mod:`robot.link.__main__`), which the launcher starts: the link's
processes run on the robot side alone.
"""

from __future__ import annotations

import gc
import json
import signal
import sys
import threading

import numpy as np
from google.protobuf.json_format import MessageToDict

from robot.cell import Cell
from robot.errors import CellConfigError, LinkConfigError
from robot.link.config import LinkConfig


def pin_to(cpu: int | None) -> None:
    """This process (every thread it starts) on CPU ``cpu`` (None: left as it is)."""
    if cpu is None:
        return
    from robot.link.realtime import pin

    try:
        pin({cpu})
    except OSError as exc:
        raise LinkConfigError(f"--cpu {cpu}: cannot run on that CPU ({exc})") from None


def _realtime_process() -> None:
    """Settings for a process that must answer within a cycle: the GIL handed over within
    0.2 ms rather than 5 (a Zenoh callback thread must not hold the EGM thread up), and
    what exists at start-up kept out of the garbage collector's sweeps."""
    sys.setswitchinterval(0.0002)
    gc.collect()
    gc.freeze()


def stop_on_signals() -> threading.Event:
    stop = threading.Event()
    for number in (signal.SIGINT, signal.SIGTERM):
        signal.signal(number, lambda *_: stop.set())
    return stop


def serve_until_stopped(service, stop: threading.Event) -> int:
    """Waits for SIGINT/SIGTERM, winds ``service`` down, closes it and prints its last status
    as JSON; exit 1, with a one-line error, if the service's thread ended on its own."""
    try:
        while not stop.wait(0.2) and service.serving:
            pass
        if service.serving:
            service.wind_down()
    finally:
        died = not service.serving and not stop.is_set()
        status = service.status()
        service.close()
    print(json.dumps(MessageToDict(status, preserving_proto_field_name=True)), flush=True)
    if died:
        print(f"robocue: {type(service).__name__}: its serving thread ended", file=sys.stderr)
        return 1
    return 0


def serve_bridge(config: LinkConfig, cell: Cell, cpu: int | None = None) -> int:
    """Serves the EGM bridge of ``config`` for ``cell`` until stopped."""
    from robot.link.bridge import EgmBridge

    pin_to(cpu)
    stop = stop_on_signals()
    bridge = EgmBridge(config, cell)
    _realtime_process()
    bridge.start()
    egm = config.egm
    if not egm.controller_port and egm.controller_address.startswith("127."):
        print(f"robocue: warning: {config.source}: [egm] controller_port = 0 on loopback: EGM "
              "is taken from any local port; name the controller's port", file=sys.stderr,
              flush=True)
    print(f"bridge: serving EGM on {egm.bridge_address}:{egm.bridge_port}"
          + (f" and {egm.track_port} (track)" if egm.track == "own" else "")
          + f", commands on {bridge.keys.joint_command}", flush=True)
    return serve_until_stopped(bridge, stop)


def start_position(text: str, cell: Cell) -> np.ndarray:
    """``--start``'s value: seven axis positions (track [m], joints 1-6 [rad]) inside the
    cell's working limits."""
    try:
        values = np.array([float(v) for v in text.split(",")])
    except ValueError:
        raise CellConfigError(f"--start {text}: expected seven numbers separated by commas") from None
    if values.shape != (7,) or not np.isfinite(values).all():
        raise CellConfigError(f"--start {text}: expected seven finite numbers (track m, joints rad)")
    outside = (values < cell.lower) | (values > cell.upper)
    if outside.any():
        axis = int(np.argmax(outside))
        raise CellConfigError(f"--start {text}: axis {axis} at {values[axis]:g} is outside its "
                              f"working range {cell.lower[axis]:g} .. {cell.upper[axis]:g}")
    return values


def serve_mock(config: LinkConfig, cell: Cell, cpu: int | None = None,
               start: str | None = None) -> int:
    """Serves the mock controller of ``config`` for ``cell``, its robot at ``start`` (the
    ``--start`` text; None: the cell's neutral pose), until stopped."""
    from robot.link.mock.controller import MockController

    pin_to(cpu)
    where = None if start is None else start_position(start, cell)
    stop = stop_on_signals()
    mock = MockController(config, cell, start=where)
    _realtime_process()
    mock.start()
    print(f"mock-robot: sending EGM to {config.egm.bridge_address}:{config.egm.bridge_port} "
          f"every {config.mock.cycle * 1000:.3f} ms", flush=True)
    return serve_until_stopped(mock, stop)
