"""ControllerFeedback: the controller's joint states as the bridge reports them during a run.

Each ``joints/state`` message is recorded into the run database (table
``controller_feedback``) and kept for the report. A message that does not decode, or does
not carry the seven axes with finite values, is not recorded: it is counted, and the first
such message's fault is kept, so that the run can record the loss as an event and fail
(the recording is meant to hold every state the controller reported).
"""

from __future__ import annotations

import math
import threading

import numpy as np

from pipeline.chain.recording import MotionRecorder
from robot.errors import MessageError
from robot.link.messages import AXES, JointState, decode


class ControllerFeedback:
    """Takes the bridge's joint-state messages (from the Zenoh thread) into ``motion``."""

    def __init__(self, motion: MotionRecorder):
        self._motion = motion
        self._rows: list[list[float]] = []  # (t [s], track [m], q1..q6 [rad])
        self._lock = threading.Lock()
        self.unreadable = 0
        self.first_fault = ""

    def on_sample(self, sample) -> None:
        """The Zenoh subscriber's callback."""
        self.take(sample.payload.to_bytes())

    def take(self, data: bytes) -> None:
        """One message as it came off the wire."""
        try:
            state = decode(JointState, data)
        except MessageError as exc:
            self._unreadable(str(exc))
            return
        positions = list(state.positions)
        if len(positions) != AXES:
            self._unreadable(f"JointState: {len(positions)} positions, expected {AXES}")
            return
        if not all(math.isfinite(v) for v in (state.controller_time, *positions)):
            self._unreadable(f"JointState: non-finite time or position at "
                             f"t={state.controller_time}")
            return
        self._motion.feedback(state.controller_time, positions, state.motors_on,
                              state.mci_state)
        with self._lock:
            self._rows.append([state.controller_time, *positions])

    def _unreadable(self, fault: str) -> None:
        with self._lock:
            self.unreadable += 1
            self.first_fault = self.first_fault or fault

    def positions(self) -> np.ndarray | None:
        """What was taken so far, (N, 8): controller time [s], track [m], q1..q6 [rad];
        None if nothing was."""
        with self._lock:
            return np.array(self._rows) if self._rows else None
